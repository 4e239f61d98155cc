//! Friction-stir-welding metrics as pure functions on plain arrays.
//!
//! Units are SI throughout: positions and lengths in m, times in s, velocities in m/s,
//! temperatures in K. Positions are `[f64; N]` (`N` = 2 or 3), so one body serves 2D and 3D.
//! Every function validates its input (lengths, finiteness, ranges) and returns a
//! [`MetricError`] naming the bad value instead of panicking.
#![warn(missing_docs)]
#![forbid(unsafe_code)]

use std::fmt;

/// Largest number of raster cells [`solid_fraction`] accepts (guards against a cell edge
/// that is tiny compared with the region).
pub const MAX_RASTER_CELLS: usize = 1 << 30;
/// Largest number of histogram bins [`mass_transfer`] and [`mixing_profile`] accept.
pub const MAX_BINS: usize = 1 << 24;
/// Integral displacement over tool circumference, d/L_tool (dimensionless), above which
/// (strictly) an automaton counts as transported by [`mass_transfer`].
pub const TRANSFER_THRESHOLD: f64 = 0.15;
/// d/L_tool (dimensionless) from which (inclusive) transfer counts as intense.
pub const INTENSE_THRESHOLD: f64 = 0.5;

/// Why a metric could not be computed.
#[derive(Debug, Clone, PartialEq)]
pub enum MetricError {
    /// A scalar argument or an array element is invalid.
    InvalidValue {
        /// Name of the argument, with the index for an array element (e.g. `radii[3]`).
        what: String,
        /// The offending value (the bad component for a position).
        value: f64,
        /// Its unit ("m", "s", "K", or "" if dimensionless).
        unit: &'static str,
        /// The violated requirement, e.g. "positive and finite".
        requirement: String,
    },
    /// An array that must hold one entry per automaton has the wrong length.
    LengthMismatch {
        /// Name of the array.
        what: &'static str,
        /// Its length.
        found: usize,
        /// The length required.
        expected: usize,
    },
    /// An array that must not be empty is empty.
    Empty(&'static str),
}

impl fmt::Display for MetricError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InvalidValue {
                what,
                value,
                unit,
                requirement,
            } => {
                let sp = if unit.is_empty() { "" } else { " " };
                write!(f, "{what} {value}{sp}{unit} must be {requirement}")
            }
            Self::LengthMismatch {
                what,
                found,
                expected,
            } => write!(
                f,
                "{what} has {found} entries but {expected} are required (one per automaton)"
            ),
            Self::Empty(what) => write!(f, "{what} is empty"),
        }
    }
}

impl std::error::Error for MetricError {}

type Res<T> = Result<T, MetricError>;

fn invalid(
    what: impl Into<String>,
    value: f64,
    unit: &'static str,
    req: impl Into<String>,
) -> MetricError {
    let (what, requirement) = (what.into(), req.into());
    MetricError::InvalidValue {
        what,
        value,
        unit,
        requirement,
    }
}

fn is_pos(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

fn is_nonneg(x: f64) -> bool {
    x.is_finite() && x >= 0.0
}

/// `Ok(())` if `ok`, else an [`MetricError::InvalidValue`].
fn ensure(ok: bool, what: &'static str, v: f64, unit: &'static str, req: &'static str) -> Res<()> {
    if ok {
        Ok(())
    } else {
        Err(invalid(what, v, unit, req))
    }
}

fn pos(what: &'static str, v: f64, unit: &'static str) -> Res<()> {
    ensure(is_pos(v), what, v, unit, "positive and finite")
}

fn nonneg(what: &'static str, v: f64, unit: &'static str) -> Res<()> {
    ensure(is_nonneg(v), what, v, unit, "non-negative and finite")
}

fn finite(what: &'static str, v: f64, unit: &'static str) -> Res<()> {
    ensure(v.is_finite(), what, v, unit, "finite")
}

fn fraction(what: &'static str, v: f64) -> Res<()> {
    ensure(is_nonneg(v) && v <= 1.0, what, v, "", "in [0, 1]")
}

fn check_len(what: &'static str, found: usize, expected: usize) -> Res<()> {
    if found == expected {
        Ok(())
    } else {
        Err(MetricError::LengthMismatch {
            what,
            found,
            expected,
        })
    }
}

fn check_axis(what: &'static str, axis: usize, dim: usize) -> Res<()> {
    let req = || format!("below the dimension {dim}");
    (axis < dim)
        .then_some(())
        .ok_or_else(|| invalid(what, axis as f64, "", req()))
}

/// Every component of every point finite.
fn check_points<const N: usize>(what: &str, pts: &[[f64; N]], unit: &'static str) -> Res<()> {
    for (i, p) in pts.iter().enumerate() {
        if let Some(&v) = p.iter().find(|c| !c.is_finite()) {
            return Err(invalid(format!("{what}[{i}] component"), v, unit, "finite"));
        }
    }
    Ok(())
}

/// A predicate on one value and its description for the error message.
type Rule = (fn(f64) -> bool, &'static str);
const FINITE: Rule = (f64::is_finite, "finite");
const POSITIVE: Rule = (is_pos, "positive and finite");
const NONNEG: Rule = (is_nonneg, "non-negative and finite");

/// Every element satisfies `rule`.
fn check_all(what: &str, xs: &[f64], unit: &'static str, (ok, req): Rule) -> Res<()> {
    match xs.iter().position(|&x| !ok(x)) {
        Some(i) => Err(invalid(format!("{what}[{i}]"), xs[i], unit, req)),
        None => Ok(()),
    }
}

/// Axis-aligned box enclosing the weld (corners in m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeldRegion<const N: usize> {
    /// Lower corner, m.
    pub min: [f64; N],
    /// Upper corner, m; above `min` on every axis.
    pub max: [f64; N],
}

impl<const N: usize> WeldRegion<N> {
    /// Checked constructor: corners (m) finite and `min[k] < max[k]` on every axis.
    pub fn new(min: [f64; N], max: [f64; N]) -> Result<Self, MetricError> {
        let region = Self { min, max };
        region.validate()?;
        Ok(region)
    }

    fn validate(&self) -> Res<()> {
        check_points("region corner", &[self.min, self.max], "m")?;
        for k in 0..N {
            pos("region extent (max - min)", self.max[k] - self.min[k], "m")?;
        }
        Ok(())
    }
}

/// Clamped index of coordinate `x` (m) on a grid of `n` cells of edge `b` from `min`.
fn grid_index(x: f64, min: f64, b: f64, n: usize) -> usize {
    let t = ((x - min) / b).floor();
    if t >= (n - 1) as f64 {
        n - 1
    } else if t > 0.0 {
        t as usize
    } else {
        0
    }
}

/// Calls `f` on every index of the inclusive box `lo..=hi`, axis 0 fastest.
fn for_each_index<const N: usize>(lo: [usize; N], hi: [usize; N], mut f: impl FnMut(&[usize; N])) {
    let mut idx = lo;
    loop {
        f(&idx);
        let mut k = 0;
        loop {
            if k == N {
                return;
            }
            if idx[k] < hi[k] {
                idx[k] += 1;
                break;
            }
            idx[k] = lo[k];
            k += 1;
        }
    }
}

/// Solid fraction (dimensionless) of `region`: the share of raster cells whose centre lies
/// inside at least one disc/ball (closed: distance ≤ radius) of an automaton.
///
/// * `centres` — automaton centres, m; `radii` — their radii, m (positive), one per centre.
///   Automata partly outside the region count where they overlap it.
/// * `cell` — raster cell edge, m (a few times finer than an automaton). Axis `k` is cut into
///   `max(1, round(extent_k / cell))` equal cells, so the cells tile the region exactly and
///   their edge is `cell` to within half a cell over the extent.
///
/// Cost O(cells + particles): particles are binned on a grid of edge ≥ one diameter and each
/// cell tests only the particles of its bin. Errors on invalid input or more than
/// [`MAX_RASTER_CELLS`] cells.
pub fn solid_fraction<const N: usize>(
    centres: &[[f64; N]],
    radii: &[f64],
    region: &WeldRegion<N>,
    cell: f64,
) -> Result<f64, MetricError> {
    pos("raster cell", cell, "m")?;
    region.validate()?;
    check_len("radii", radii.len(), centres.len())?;
    check_points("centres", centres, "m")?;
    check_all("radii", radii, "m", POSITIVE)?;
    let (lo, ext): ([f64; N], [f64; N]) = (
        region.min,
        std::array::from_fn(|k| region.max[k] - region.min[k]),
    );
    let mut n_cells = [1usize; N];
    let mut total = 1.0f64;
    for k in 0..N {
        let nk = (ext[k] / cell).round().max(1.0);
        total *= nk;
        if total > MAX_RASTER_CELLS as f64 {
            let req = format!("at most {MAX_RASTER_CELLS} (MAX_RASTER_CELLS)");
            return Err(invalid("raster cell count", total, "", req));
        }
        n_cells[k] = nk as usize;
    }
    let h: [f64; N] = std::array::from_fn(|k| ext[k] / n_cells[k] as f64);

    // Bin grid: edge ≥ one diameter and one cell, doubled until at most max(4·particles, 64) bins.
    let r_max = radii.iter().fold(0.0f64, |a, &r| a.max(r));
    let bin_limit = centres.len().saturating_mul(4).max(64) as f64;
    let mut b = h.iter().fold(2.0 * r_max, |a, &x| a.max(x));
    let nb: [usize; N] = loop {
        let per_axis: [f64; N] = std::array::from_fn(|k| (ext[k] / b).ceil().max(1.0));
        if per_axis.iter().product::<f64>() <= bin_limit {
            break per_axis.map(|x| x as usize);
        }
        b *= 2.0;
    };
    let flat = |idx: &[usize; N]| (0..N).rev().fold(0, |acc, k| acc * nb[k] + idx[k]);
    let mut bins: Vec<Vec<usize>> = vec![Vec::new(); nb.iter().product()];
    for (i, (c, &r)) in centres.iter().zip(radii).enumerate() {
        if (0..N).any(|k| c[k] + r < region.min[k] || c[k] - r > region.max[k]) {
            continue; // cannot contain a cell centre
        }
        let first = std::array::from_fn(|k| grid_index(c[k] - r, lo[k], b, nb[k]));
        let last = std::array::from_fn(|k| grid_index(c[k] + r, lo[k], b, nb[k]));
        for_each_index(first, last, |idx| bins[flat(idx)].push(i));
    }

    // Stream over the cells (no per-cell or per-axis storage).
    let mut solid = 0usize;
    for_each_index([0; N], n_cells.map(|n| n - 1), |idx| {
        let p: [f64; N] = std::array::from_fn(|k| lo[k] + (idx[k] as f64 + 0.5) * h[k]);
        let bin = flat(&std::array::from_fn(|k| grid_index(p[k], lo[k], b, nb[k])));
        let inside = |&i: &usize| {
            let d2: f64 = (0..N).map(|k| (p[k] - centres[i][k]).powi(2)).sum();
            d2 <= radii[i] * radii[i]
        };
        solid += usize::from(bins[bin].iter().any(inside));
    });
    Ok(solid as f64 / total)
}

/// Porosity of the weld (dimensionless): `1 − solid_now / solid_intact`, the share of the
/// intact solid fraction that is now void. Both fractions must lie in [0, 1] and
/// `solid_intact` must be positive. Negative when the weld is denser than the intact block.
pub fn porosity(solid_now: f64, solid_intact: f64) -> Result<f64, MetricError> {
    fraction("current solid fraction", solid_now)?;
    fraction("intact solid fraction", solid_intact)?;
    pos("intact solid fraction", solid_intact, "")?;
    Ok(1.0 - solid_now / solid_intact)
}

/// Accumulates the integral displacement `d_i = ∫|v_i| dt` (m) of every automaton.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PathIntegrator {
    distances: Vec<f64>,
}

impl PathIntegrator {
    /// An integrator for `n` automata, all at 0 m.
    pub fn new(n: usize) -> Self {
        Self {
            distances: vec![0.0; n],
        }
    }

    /// Follow a renumbering of the automata (`Simulation::reorder`): each distance moves with
    /// its automaton.
    pub fn permute(&mut self, p: &mca_core::Permutation) -> mca_core::Result<()> {
        p.apply(&mut self.distances)
    }

    /// Adds `|v_i| · dt` (rectangle rule) for velocities in m/s, one per automaton, over a
    /// step `dt` in s (≥ 0). On error nothing is accumulated.
    pub fn add<const N: usize>(
        &mut self,
        velocities: &[[f64; N]],
        dt: f64,
    ) -> Result<(), MetricError> {
        check_len("velocities", velocities.len(), self.distances.len())?;
        nonneg("time step", dt, "s")?;
        check_points("velocities", velocities, "m/s")?;
        for (d, v) in self.distances.iter_mut().zip(velocities) {
            *d += v.iter().map(|c| c * c).sum::<f64>().sqrt() * dt;
        }
        Ok(())
    }

    /// As [`PathIntegrator::add`] with the speeds |v_i| (m/s) given directly, one per automaton,
    /// so a caller need not collect its velocities into an array every step. If it fails,
    /// nothing is added.
    pub fn add_speeds<I>(&mut self, speeds: I, dt: f64) -> Result<(), MetricError>
    where
        I: Iterator<Item = f64> + Clone,
    {
        nonneg("time step", dt, "s")?;
        let mut n = 0;
        for (k, s) in speeds.clone().enumerate() {
            if !s.is_finite() {
                return Err(MetricError::InvalidValue {
                    what: format!("speeds[{k}]"),
                    value: s,
                    unit: "m/s",
                    requirement: "must be finite".into(),
                });
            }
            n += 1;
        }
        check_len("speeds", n, self.distances.len())?;
        for (d, s) in self.distances.iter_mut().zip(speeds) {
            *d += s * dt;
        }
        Ok(())
    }

    /// Integral displacement of every automaton so far, m.
    pub fn distances(&self) -> &[f64] {
        &self.distances
    }
}

/// The path length of every automaton's trajectory sampled at a fixed physical interval Δτ (s):
/// `Σ_k |x_i(t_k) − x_i(t_{k−1})|` (m), `t_k = t_0 + k Δτ` (the first step at or after each).
///
/// The mass-transfer metric's `∫|v| dt` ([`PathIntegrator`]) also adds up every oscillation of
/// an automaton about its place — the plates' elastic ringing, which in an explicit particle
/// model grows with resolution (more, faster modes). Sampled at an interval much longer than
/// the ringing and much shorter than the stirring, a vibration of amplitude `a` adds at most
/// `2a` per sample instead of `4a` per period, while a transported automaton's path is kept: an
/// automaton carried round the pin at most at the pin's angular velocity ω, sampled every 1/16
/// revolution, has its arc underestimated by at most `1 − sin(π/16)/(π/16)` = 0.64 %
/// ([`SampledPath::revolution_interval`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SampledPath {
    /// Sampling interval Δτ (s).
    interval: f64,
    /// Time of the next sample (s).
    next: f64,
    /// Positions at the last sample (m).
    last: Vec<[f64; 3]>,
    /// Sampled path so far (m).
    lengths: Vec<f64>,
}

impl SampledPath {
    /// Samples per revolution of the pin chosen by [`SampledPath::revolution_interval`].
    pub const PER_REVOLUTION: f64 = 16.0;

    /// The interval (s) in which the pin's surface moves 1/16 of its circumference, `πD /
    /// (16 max(ωD/2, V))`, for a pin of diameter `diameter` (m) rotating at `omega` (rad/s) and
    /// travelling at `v_trans` (m/s): no automaton stirred by the pin turns faster.
    pub fn revolution_interval(
        diameter: f64,
        omega: f64,
        v_trans: f64,
    ) -> Result<f64, MetricError> {
        pos("pin diameter", diameter, "m")?;
        nonneg("pin angular velocity |ω|", omega.abs(), "rad/s")?;
        nonneg("welding speed |V_trans|", v_trans.abs(), "m/s")?;
        let v = (0.5 * omega.abs() * diameter).max(v_trans.abs());
        pos("pin surface speed max(|ω|D/2, |V_trans|)", v, "m/s")?;
        Ok(std::f64::consts::PI * diameter / (Self::PER_REVOLUTION * v))
    }

    /// Start sampling at time `t` (s) from `positions` (m, one per automaton; 2D positions
    /// have z = 0), every `interval` (s, > 0).
    pub fn start<const N: usize>(
        t: f64,
        positions: &[[f64; N]],
        interval: f64,
    ) -> Result<Self, MetricError> {
        pos("sampling interval", interval, "s")?;
        if !t.is_finite() {
            return Err(invalid("start time", t, "s", "finite"));
        }
        check_points("positions", positions, "m")?;
        Ok(Self {
            interval,
            next: t + interval,
            last: positions.iter().map(pad).collect(),
            lengths: vec![0.0; positions.len()],
        })
    }

    /// Sampling interval Δτ (s); 0 before [`SampledPath::start`].
    pub fn interval(&self) -> f64 {
        self.interval
    }

    /// Whether a sample is due at time `t` (s).
    pub fn due(&self, t: f64) -> bool {
        self.interval > 0.0 && t >= self.next
    }

    /// Take a sample at time `t` (s) if one is due: each automaton's path grows by the distance
    /// from its last sampled position to `positions` (m). Returns whether a sample was taken.
    /// On error nothing changes.
    pub fn observe<const N: usize>(
        &mut self,
        t: f64,
        positions: &[[f64; N]],
    ) -> Result<bool, MetricError> {
        if !self.due(t) {
            return Ok(false);
        }
        self.sample(positions)?;
        self.next += self.interval;
        if self.next <= t {
            // A step longer than the interval: the samples follow the steps.
            self.next = t + self.interval;
        }
        Ok(true)
    }

    /// Take a sample now, whether one is due or not (at the end of the welding stage, so that
    /// the last part interval is not lost). On error nothing changes.
    pub fn sample<const N: usize>(&mut self, positions: &[[f64; N]]) -> Result<(), MetricError> {
        check_len("positions", positions.len(), self.last.len())?;
        check_points("positions", positions, "m")?;
        for ((l, last), p) in self.lengths.iter_mut().zip(&mut self.last).zip(positions) {
            let p = pad(p);
            *l += ((p[0] - last[0]).powi(2) + (p[1] - last[1]).powi(2) + (p[2] - last[2]).powi(2))
                .sqrt();
            *last = p;
        }
        Ok(())
    }

    /// Follow a renumbering of the automata (`Simulation::reorder`).
    pub fn permute(&mut self, p: &mca_core::Permutation) -> mca_core::Result<()> {
        p.apply(&mut self.last)?;
        p.apply(&mut self.lengths)
    }

    /// Sampled path of every automaton up to its last sample, m.
    pub fn lengths(&self) -> &[f64] {
        &self.lengths
    }
}

fn pad<const N: usize>(p: &[f64; N]) -> [f64; 3] {
    let mut q = [0.0; 3];
    q[..N].copy_from_slice(p);
    q
}

/// Histogram of mass transfer, in units of d/L_tool (dimensionless).
#[derive(Debug, Clone, PartialEq)]
pub struct MassTransfer {
    /// Bins `(lo, hi, count)` in d/L_tool from [`TRANSFER_THRESHOLD`] up to the largest value;
    /// an automaton counts in the bin with `lo ≤ d/L < hi` (d/L = 0.15 itself is excluded).
    pub bins: Vec<(f64, f64, usize)>,
    /// Number of automata with d/L_tool > 0.15.
    pub counted: usize,
    /// Number of automata with d/L_tool ≥ 0.5.
    pub intense: usize,
    /// `intense / distances.len()`: the denominator is every automaton passed in, not only
    /// the transported ones, so pass the population you want the share of (e.g. the plates).
    pub intense_share: f64,
}

/// Mass-transfer histogram of the integral displacements `distances` (m, ≥ 0) normalised by
/// the tool circumference `tool_circumference` (m, > 0), in bins of `bin_width` (in d/L_tool,
/// > 0) starting at d/L = 0.15. Errors on empty input or more than [`MAX_BINS`] bins.
pub fn mass_transfer(
    distances: &[f64],
    tool_circumference: f64,
    bin_width: f64,
) -> Result<MassTransfer, MetricError> {
    pos("tool circumference", tool_circumference, "m")?;
    pos("bin width (in d/L_tool)", bin_width, "")?;
    if distances.is_empty() {
        return Err(MetricError::Empty("distances"));
    }
    check_all("distances", distances, "m", NONNEG)?;
    let (t, w) = (TRANSFER_THRESHOLD, bin_width);
    let ratios: Vec<f64> = distances.iter().map(|d| d / tool_circumference).collect();
    let top = ratios.iter().fold(0.0f64, |a, &r| a.max(r));
    let edge = |k: usize| t + k as f64 * w;
    let mut bins = Vec::new();
    if top > t {
        let nb = ((top - t) / w).floor() + 1.0;
        if nb > MAX_BINS as f64 {
            let req = format!("at most {MAX_BINS} (MAX_BINS)");
            return Err(invalid("histogram bin count", nb, "", req));
        }
        let mut nb = nb as usize;
        while edge(nb) <= top {
            nb += 1; // rounding of the edges
        }
        bins = (0..nb).map(|k| (edge(k), edge(k + 1), 0)).collect();
    }
    let (mut counted, mut intense) = (0, 0);
    for &r in &ratios {
        if r > t {
            counted += 1;
            // Estimate, then make membership agree with the reported edges.
            let mut k = (((r - t) / w).floor() as usize).min(bins.len() - 1);
            while k > 0 && r < bins[k].0 {
                k -= 1;
            }
            while k + 1 < bins.len() && r >= bins[k + 1].0 {
                k += 1;
            }
            bins[k].2 += 1;
        }
        intense += usize::from(r >= INTENSE_THRESHOLD);
    }
    let intense_share = intense as f64 / distances.len() as f64;
    Ok(MassTransfer {
        bins,
        counted,
        intense,
        intense_share,
    })
}

/// Number of bonded pairs N_l against the pin path S.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BondSeries {
    /// Pin path, m.
    pub s: Vec<f64>,
    /// Bonded pairs at that path (a count, stored as f64).
    pub n: Vec<f64>,
}

impl BondSeries {
    /// An empty series.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends a sample: pin path `s` in m, `n` bonded pairs; both must be finite.
    pub fn push(&mut self, s: f64, n: f64) -> Result<(), MetricError> {
        finite("pin path", s, "m")?;
        finite("bonded pair count", n, "")?;
        self.s.push(s);
        self.n.push(n);
        Ok(())
    }

    /// Least-squares slope dN_l/dS (pairs per m) over the samples with `s ≥ s0` (m); `None`
    /// with fewer than two such samples or no spread in `s`. Samples pair up by index; the
    /// surplus of the longer field and non-finite samples are ignored.
    pub fn slope_after(&self, s0: f64) -> Option<f64> {
        let pts = || {
            let ok = move |(s, n): &(&f64, &f64)| s.is_finite() && n.is_finite() && **s >= s0;
            self.s.iter().zip(&self.n).filter(ok)
        };
        let count = pts().count() as f64;
        let ms = pts().map(|(s, _)| s).sum::<f64>() / count;
        let mn = pts().map(|(_, n)| n).sum::<f64>() / count;
        let sxx: f64 = pts().map(|(s, _)| (s - ms).powi(2)).sum();
        let sxy: f64 = pts().map(|(s, n)| (s - ms) * (n - mn)).sum();
        (count >= 2.0 && sxx > 0.0).then(|| sxy / sxx)
    }

    /// RMS deviation (pairs) of N_l from the least-squares line of [`BondSeries::slope_after`]
    /// over the samples with `S ≥ s0` (m): the roughness of the curve; `None` where the slope is.
    pub fn roughness_after(&self, s0: f64) -> Option<f64> {
        let b = self.slope_after(s0)?;
        let pts: Vec<(f64, f64)> = self
            .s
            .iter()
            .zip(&self.n)
            .filter(|(s, n)| s.is_finite() && n.is_finite() && **s >= s0)
            .map(|(s, n)| (*s, *n))
            .collect();
        let k = pts.len() as f64;
        let ms = pts.iter().map(|p| p.0).sum::<f64>() / k;
        let mn = pts.iter().map(|p| p.1).sum::<f64>() / k;
        let ss: f64 = pts
            .iter()
            .map(|p| (p.1 - mn - b * (p.0 - ms)).powi(2))
            .sum();
        Some((ss / k).sqrt())
    }
}

/// Mixing profile across the joint. Automata with `along_range.0 ≤ x[along_axis] ≤
/// along_range.1` (m) are binned by `x[across_axis]` into `bins = (lo, hi, count)` equal bins
/// over [lo, hi] (m; automata outside are skipped, `hi` falls in the last bin). `plate[i]` is
/// the plate of origin, 0 or 1. Returns per bin `(centre m, fraction of plate 1, count)`; an
/// empty bin has fraction NaN.
pub fn mixing_profile<const N: usize>(
    centres: &[[f64; N]],
    plate: &[u8],
    across_axis: usize,
    along_range: (f64, f64),
    along_axis: usize,
    bins: (f64, f64, usize),
) -> Result<Vec<(f64, f64, usize)>, MetricError> {
    check_len("plate", plate.len(), centres.len())?;
    check_axis("across axis", across_axis, N)?;
    check_axis("along axis", along_axis, N)?;
    let ((a0, a1), (lo, hi, nb)) = (along_range, bins);
    check_points(
        "ranges (along start, end; bins start, end)",
        &[[a0, a1, lo, hi]],
        "m",
    )?;
    pos("along range length", a1 - a0, "m")?;
    pos("bin range length", hi - lo, "m")?;
    if nb == 0 || nb > MAX_BINS {
        let req = format!("in 1..={MAX_BINS} (MAX_BINS)");
        return Err(invalid("bin count", nb as f64, "", req));
    }
    check_points("centres", centres, "m")?;
    if let Some(i) = plate.iter().position(|&p| p > 1) {
        let what = format!("plate[{i}]");
        return Err(invalid(what, f64::from(plate[i]), "", "0 or 1"));
    }
    let w = (hi - lo) / nb as f64;
    let (mut count, mut ones) = (vec![0usize; nb], vec![0usize; nb]);
    for (p, &pl) in centres.iter().zip(plate) {
        let (a, x) = (p[along_axis], p[across_axis]);
        if a < a0 || a > a1 || x < lo || x > hi {
            continue;
        }
        let k = grid_index(x, lo, w, nb);
        count[k] += 1;
        ones[k] += usize::from(pl);
    }
    // 0/0 gives the documented NaN for an empty bin.
    let bin = |k: usize| {
        let f = ones[k] as f64 / count[k] as f64;
        (lo + (k as f64 + 0.5) * w, f, count[k])
    };
    Ok((0..nb).map(bin).collect())
}

/// Mixing index (dimensionless; 0 = unmixed, 1 = fully mixed) of a [`mixing_profile`]: the
/// count-weighted mean over non-empty bins of `2·min(f, 1 − f)`, `f` the plate-1 fraction
/// (clamped to [0, 1]; bins with non-finite `f` are skipped). 0 if no bin holds an automaton.
pub fn mixing_index(profile: &[(f64, f64, usize)]) -> f64 {
    let (mut sum, mut total) = (0.0, 0usize);
    for &(_, f, n) in profile.iter().filter(|b| b.2 > 0 && b.1.is_finite()) {
        let f = f.clamp(0.0, 1.0);
        sum += 2.0 * f.min(1.0 - f) * n as f64;
        total += n;
    }
    if total > 0 {
        sum / total as f64
    } else {
        0.0
    }
}

/// Width of the stirred zone on each side of the joint, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StirredWidth {
    /// Advancing side, m.
    pub advancing: f64,
    /// Retreating side, m.
    pub retreating: f64,
}

/// Linear-interpolation quantile (Hyndman–Fan type 7, numpy's default) of `v`; 0 if empty.
fn quantile_of(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    let h = q * v.len().saturating_sub(1) as f64;
    let i = h.floor() as usize;
    match (v.get(i), v.get(i + 1)) {
        (Some(&a), Some(&b)) => a + (h - i as f64) * (b - a),
        (Some(&a), None) => a,
        _ => 0.0,
    }
}

/// Stirred-zone width on the advancing and retreating sides (m).
///
/// Automata with integral displacement `distances[i] ≥ threshold` (m) are stirred. With
/// `diff = centres_ref[i][across_axis] − joint` (REFERENCE positions, m), an automaton is on
/// the advancing side when `diff` has the sign of `advancing_sign` (non-zero), on the
/// retreating side for the opposite sign; `diff = 0` belongs to neither. Each side's width is
/// the `quantile` (in [0, 1], e.g. 0.95) of `|diff|` over its stirred automata, interpolated
/// linearly between order statistics (type 7); 0 if there are none.
pub fn stirred_width<const N: usize>(
    centres_ref: &[[f64; N]],
    distances: &[f64],
    threshold: f64,
    joint: f64,
    across_axis: usize,
    advancing_sign: f64,
    quantile: f64,
) -> Result<StirredWidth, MetricError> {
    check_len("distances", distances.len(), centres_ref.len())?;
    check_axis("across axis", across_axis, N)?;
    nonneg("stirring threshold", threshold, "m")?;
    finite("joint position", joint, "m")?;
    let ok = advancing_sign.is_finite() && advancing_sign != 0.0;
    ensure(
        ok,
        "advancing sign",
        advancing_sign,
        "",
        "non-zero and finite",
    )?;
    fraction("quantile", quantile)?;
    check_points("reference centres", centres_ref, "m")?;
    check_all("distances", distances, "m", NONNEG)?;
    let (mut adv, mut ret) = (Vec::new(), Vec::new());
    for (p, &d) in centres_ref.iter().zip(distances) {
        if d < threshold {
            continue;
        }
        let diff = p[across_axis] - joint;
        let s = if advancing_sign > 0.0 { diff } else { -diff };
        if s > 0.0 {
            adv.push(diff.abs());
        } else if s < 0.0 {
            ret.push(diff.abs());
        }
    }
    let advancing = quantile_of(&mut adv, quantile);
    let retreating = quantile_of(&mut ret, quantile);
    Ok(StirredWidth {
        advancing,
        retreating,
    })
}

/// The hottest automaton.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak<const N: usize> {
    /// Peak temperature, K.
    pub value: f64,
    /// Index of the automaton (the first one on a tie).
    pub index: usize,
    /// Its position minus the pin centre, m.
    pub offset: [f64; N],
}

/// Hottest automaton of `temperatures` (K, finite, one per centre in m) and its offset from
/// the pin centre `pin` (m). Errors on empty input, length mismatch or non-finite values.
pub fn temperature_peak<const N: usize>(
    temperatures: &[f64],
    centres: &[[f64; N]],
    pin: [f64; N],
) -> Result<Peak<N>, MetricError> {
    if temperatures.is_empty() {
        return Err(MetricError::Empty("temperatures"));
    }
    check_len("centres", centres.len(), temperatures.len())?;
    check_all("temperatures", temperatures, "K", FINITE)?;
    check_points("centres", centres, "m")?;
    check_points("pin centre", &[pin], "m")?;
    let mut index = 0;
    for (i, &t) in temperatures.iter().enumerate() {
        if t > temperatures[index] {
            index = i;
        }
    }
    let (value, offset) = (
        temperatures[index],
        std::array::from_fn(|k| centres[index][k] - pin[k]),
    );
    Ok(Peak {
        value,
        index,
        offset,
    })
}

/// Where `offset` (m, from the pin centre) lies for a tool moving towards +`weld_axis`:
/// `("front" | "behind", "advancing" | "retreating")`. Along the weld ≥ 0 is "front"; across,
/// the advancing side is where `offset[across_axis]` has the sign of `advancing_sign`, and 0
/// counts as "advancing". A component is "undefined" if an axis is ≥ `N`, the two axes
/// coincide, the component is not finite, or (across) `advancing_sign` is 0 or not finite.
pub fn side_of<const N: usize>(
    offset: [f64; N],
    weld_axis: usize,
    across_axis: usize,
    advancing_sign: f64,
) -> (&'static str, &'static str) {
    const U: &str = "undefined";
    if weld_axis == across_axis {
        return (U, U);
    }
    let along = match offset.get(weld_axis) {
        Some(&x) if x.is_finite() => ["behind", "front"][usize::from(x >= 0.0)],
        _ => U,
    };
    let across = match offset.get(across_axis) {
        Some(&y) if y.is_finite() && advancing_sign.is_finite() && advancing_sign != 0.0 => {
            let s = if advancing_sign > 0.0 { y } else { -y };
            ["retreating", "advancing"][usize::from(s >= 0.0)]
        }
        _ => U,
    };
    (along, across)
}

/// One point of a run's bonded-pairs record: `N_l` against time and pin path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BondCount {
    /// Simulated time (s).
    pub time: f64,
    /// Pin path travelled so far (m; 0 before the welding stage).
    pub path: f64,
    /// Bonded pairs.
    pub bonded: usize,
}

mca_core::codec_struct!([] BondCount { time, path, bonded });

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Automaton spacing (diameter of touching discs/balls), m.
    const A: f64 = 1e-3;

    fn close(got: f64, want: f64, tol: f64, what: &str) {
        println!("{what}: got {got:.6e}, want {want:.6e} ± {tol:.1e}");
        assert!(
            (got - want).abs() <= tol,
            "{what}: {got} not within {tol} of {want}"
        );
    }

    /// Simple square/cubic packing of touching automata, `n` per side, filling [0, n·A]^N.
    fn block<const N: usize>(n: usize) -> Vec<[f64; N]> {
        let at = |i: usize, k: u32| ((i / n.pow(k) % n) as f64 + 0.5) * A;
        (0..n.pow(N as u32))
            .map(|i| std::array::from_fn(|k| at(i, k as u32)))
            .collect()
    }

    #[test]
    fn square_packing_reads_pi_over_4() {
        let c = block::<2>(10);
        let r = vec![A / 2.0; c.len()];
        let whole = WeldRegion::new([0.0; 2], [10.0 * A; 2]).unwrap();
        let f = solid_fraction(&c, &r, &whole, A / 20.0).unwrap();
        close(f, PI / 4.0, 0.02 * PI / 4.0, "2D block, cell A/20");
        // A window of 7×7 periods off the packing's grid, with discs beyond its edges: the
        // continuum share is still π/4; this exercises clamped bins and outside particles.
        let window = WeldRegion::new([2.37 * A, 1.61 * A], [9.37 * A, 8.61 * A]).unwrap();
        let f = solid_fraction(&c, &r, &window, A / 20.0).unwrap();
        close(f, PI / 4.0, 0.02 * PI / 4.0, "2D window, cell A/20");
    }

    #[test]
    fn known_hole_reads_its_share_as_porosity() {
        let c = block::<2>(20);
        let (hole, rh) = ([10.0 * A, 10.0 * A], 5.0 * A);
        let outside = |p: &&[f64; 2]| (p[0] - hole[0]).hypot(p[1] - hole[1]) > rh;
        let kept: Vec<[f64; 2]> = c.iter().filter(outside).copied().collect();
        // Each disc owns an A×A tile of the block, so the removed discs own this share of it.
        let share = (c.len() - kept.len()) as f64 / c.len() as f64;
        println!("removed share {share}; circle share {}", PI * 25.0 / 400.0);
        let whole = WeldRegion::new([0.0; 2], [20.0 * A; 2]).unwrap();
        // With raster areas a0·(1 + e_i), porosity = share·(1 + ē_removed)/(1 + ē_all), so
        // |porosity − share| ≤ 2δ·share·(1 − share)/(1 − δ) if every |e_i| ≤ δ. Cell A/20 is
        // commensurate with the packing: all e_i are equal and the error cancels. Cell A/19.7
        // is not: an independent count gives e_i in [−2.2 %, +1.1 %]; take δ = 3 %.
        let bound = 2.0 * 0.03 * share * (1.0 - share) / 0.97;
        for (cell, tol) in [(A / 20.0, 1e-12), (A / 19.7, bound)] {
            let intact = solid_fraction(&c, &vec![A / 2.0; c.len()], &whole, cell).unwrap();
            let now = solid_fraction(&kept, &vec![A / 2.0; kept.len()], &whole, cell).unwrap();
            let what = format!("porosity, cell A/{:.1}", A / cell);
            close(porosity(now, intact).unwrap(), share, tol, &what);
        }
    }

    #[test]
    fn simple_cubic_packing_reads_pi_over_6() {
        let c = block::<3>(6);
        let whole = WeldRegion::new([0.0; 3], [6.0 * A; 3]).unwrap();
        let f = solid_fraction(&c, &vec![A / 2.0; c.len()], &whole, A / 20.0).unwrap();
        close(f, PI / 6.0, 0.02 * PI / 6.0, "3D simple cubic, cell A/20");
    }

    #[test]
    fn bad_raster_input_is_named() {
        let region = WeldRegion::new([0.0; 2], [A; 2]).unwrap();
        let err = |c: [f64; 2], r: &[f64], cell| {
            let e = solid_fraction(&[c], r, &region, cell).unwrap_err();
            e.to_string()
        };
        let nan = [0.0, f64::NAN];
        assert_eq!(
            err([0.0; 2], &[A], 0.0),
            "raster cell 0 m must be positive and finite"
        );
        assert_eq!(
            err(nan, &[A], A),
            "centres[0] component NaN m must be finite"
        );
        assert_eq!(
            err([0.0; 2], &[-1.0], A),
            "radii[0] -1 m must be positive and finite"
        );
        assert!(err([0.0; 2], &[], A).starts_with("radii has 0 entries but 1 are required"));
        assert!(err([0.0; 2], &[A], 1e-12).starts_with("raster cell count"));
        assert!(WeldRegion::new([0.0, 0.0], [A, 0.0]).is_err());
        assert!(porosity(0.5, 0.0).is_err() && porosity(1.2, 0.5).is_err());
        close(
            porosity(0.3, 0.6).unwrap(),
            0.5,
            1e-15,
            "porosity(0.3, 0.6)",
        );
    }

    #[test]
    fn sampled_path_keeps_the_stirring_and_drops_the_ringing() {
        // An automaton carried round a circle of radius R at ω for one revolution, ringing
        // radially with amplitude a at 50.3 times the sampling frequency, stepped at dt (ten
        // steps past the revolution, so that the 16th sample is not left to rounding).
        let (r, w, a) = (1e-3, 5000.0, 2e-6);
        let period = 2.0 * std::f64::consts::PI / w;
        let tau = SampledPath::revolution_interval(2.0 * r, w, 0.4).unwrap();
        close(tau, period / 16.0, 1e-15, "1/16 revolution");
        let f_ring = 50.3 / tau;
        let dt = tau / 4000.0;
        let at = |t: f64| {
            let rr = r + a * (2.0 * std::f64::consts::PI * f_ring * t).sin();
            [rr * (w * t).cos(), rr * (w * t).sin()]
        };
        let mut s = SampledPath::start(0.0, &[at(0.0), [0.0, 0.0]], tau).unwrap();
        let mut p = PathIntegrator::new(1);
        let steps = (period / dt).round() as usize + 10;
        let mut taken = 0;
        let mut prev = at(0.0);
        for k in 1..=steps {
            let x = at(k as f64 * dt);
            p.add(&[[(x[0] - prev[0]) / dt, (x[1] - prev[1]) / dt]], dt)
                .unwrap();
            prev = x;
            taken += usize::from(s.observe(k as f64 * dt, &[x, [0.0, 0.0]]).unwrap());
        }
        s.sample(&[prev, [0.0, 0.0]]).unwrap();
        assert_eq!(taken, 16, "one sample per 1/16 revolution");
        let arc = 2.0 * std::f64::consts::PI * r;
        // The ringing path: 4a per ring period, 50.3 periods per sample, 16 samples.
        let ringing = 4.0 * a * 50.3 * 16.0;
        println!(
            "one revolution, arc {arc:.4e} m: ∫|v|dt {:.4e} m, sampled {:.4e} m, ringing alone {ringing:.4e} m",
            p.distances()[0],
            s.lengths()[0]
        );
        // (The radial ringing speed, 2πf a = 8 m/s, adds to the 5 m/s of the stirring in
        // quadrature: ∫|v| dt is half as long again as the arc.)
        assert!(p.distances()[0] > 1.4 * arc, "∫|v| dt adds the ringing");
        let chord = 32.0 * r * (std::f64::consts::PI / 16.0).sin();
        // Each chord's ends are off the circle by at most a: at most 2a per chord.
        close(
            s.lengths()[0],
            chord,
            16.0 * 2.0 * a,
            "sampled: the 16 chords",
        );
        close(s.lengths()[1], 0.0, 0.0, "at rest");
        assert!(SampledPath::start(0.0, &[[0.0; 2]], 0.0).is_err());
        assert!(s.observe(10.0, &[[0.0; 2]]).is_err(), "wrong length");
        assert!(
            s.observe(10.0, &[[f64::NAN, 0.0], [0.0; 2]]).is_err(),
            "NaN"
        );
        assert!(SampledPath::revolution_interval(0.0, 1.0, 1.0).is_err());
        assert!(SampledPath::revolution_interval(1e-3, 0.0, 0.0).is_err());
    }

    #[test]
    fn path_integrator_sums_speed_times_dt() {
        let mut p = PathIntegrator::new(2);
        for _ in 0..2 {
            p.add(&[[3.0, 4.0], [0.0, 0.0]], 0.1).unwrap(); // |v| = 5 m/s
        }
        assert!(p.add(&[[1.0, 0.0]], 0.1).is_err() && p.add(&[[1.0, 0.0]; 2], -1.0).is_err());
        close(p.distances()[0], 1.0, 1e-15, "2 × 5 m/s × 0.1 s");
        close(p.distances()[1], 0.0, 0.0, "at rest");
        let mut q = PathIntegrator::new(1);
        q.add(&[[1.0, 2.0, -2.0]], 0.5).unwrap(); // |v| = 3 m/s
        close(q.distances()[0], 1.5, 1e-15, "3D, 3 m/s × 0.5 s");
    }

    #[test]
    fn mass_transfer_counts_known_distances() {
        let l = 0.25; // m; a power of two keeps d/L exact
        let ratios = [0.0, 0.1, 0.15, 0.16, 0.2, 0.26, 0.49, 0.5, 0.7, 1.3];
        let d: Vec<f64> = ratios.iter().map(|r| r * l).collect();
        let m = mass_transfer(&d, l, 0.1).unwrap();
        // By hand: > 0.15 are the last 7 (0.15 itself excluded); ≥ 0.5 are 0.5, 0.7, 1.3.
        assert_eq!((m.counted, m.intense), (7, 3));
        close(m.intense_share, 3.0 / 10.0, 1e-15, "intense share");
        // Bins of 0.1 from 0.15 up to 1.3 (bin 11 = [1.25, 1.35)).
        let want = [2, 1, 0, 2, 0, 1, 0, 0, 0, 0, 0, 1];
        assert_eq!(m.bins.iter().map(|b| b.2).collect::<Vec<_>>(), want);
        for (k, &(lo, hi, _)) in m.bins.iter().enumerate() {
            assert!((lo - (0.15 + 0.1 * k as f64)).abs() < 1e-12 && (hi - lo - 0.1).abs() < 1e-12);
        }
        assert!(mass_transfer(&[0.01], l, 0.1).unwrap().bins.is_empty());
        assert_eq!(
            mass_transfer(&[], l, 0.1),
            Err(MetricError::Empty("distances"))
        );
        let e = mass_transfer(&[0.0, -1.0], l, 0.1).unwrap_err().to_string();
        assert_eq!(e, "distances[1] -1 m must be non-negative and finite");
        assert!(mass_transfer(&d, 0.0, 0.1).is_err() && mass_transfer(&d, l, 0.0).is_err());
    }

    #[test]
    fn bond_slope_ignores_initial_drop() {
        let (slope, s1) = (-3000.0, 0.0095); // pairs/m after the drop; m, between samples
        let mut b = BondSeries::new();
        for k in 0..=50 {
            let s = k as f64 * 1e-3;
            let drop = 1200.0 - 2e4 * s; // transient, -2e4 pairs/m
            b.push(
                s,
                if s < s1 {
                    drop
                } else {
                    1000.0 + slope * (s - 0.01)
                },
            )
            .unwrap();
        }
        close(
            b.slope_after(s1).unwrap(),
            slope,
            1e-9 * 3000.0,
            "slope after drop",
        );
        // Including the transient must steepen the fit markedly.
        assert!(b.slope_after(0.0).unwrap() < 1.1 * slope);
        assert_eq!(b.slope_after(0.05 - 1e-6), None); // one point
        assert!(b.push(f64::NAN, 1.0).is_err() && b.s.len() == 51);
    }

    /// Roughness: a line with residuals alternating ±3 pairs (even count, so the fit stays the
    /// line) reads 3; the straight part of the series above reads 0.
    #[test]
    fn bond_series_roughness() {
        let mut b = BondSeries::new();
        for k in 0..40 {
            let s = k as f64 * 1e-4;
            let r = if k % 2 == 0 { 3.0 } else { -3.0 };
            b.push(s, 5000.0 - 1e5 * s + r).unwrap();
        }
        let rough = b.roughness_after(0.0).unwrap();
        assert!((rough - 3.0).abs() < 0.05, "{rough}");
        let mut line = BondSeries::new();
        for k in 0..10 {
            line.push(k as f64, 100.0 - 2.0 * k as f64).unwrap();
        }
        assert!(line.roughness_after(0.0).unwrap() < 1e-9);
        assert_eq!(line.roughness_after(20.0), None);
    }

    /// 60 columns along x (0.1 mm) × 40 rows across y (0.05 mm, y in ±1 mm), rows fastest.
    fn plate_grid() -> Vec<[f64; 2]> {
        let at = |i: usize| [(i / 40) as f64 + 0.5, ((i % 40) as f64 + 0.5) * 0.5 - 10.0];
        (0..2400).map(|i| at(i).map(|x| x * 1e-4)).collect()
    }

    #[test]
    fn sharp_interface_only_mixes_its_bin() {
        let c = plate_grid();
        let plate: Vec<u8> = c.iter().map(|p| u8::from(p[1] > 1e-4)).collect();
        // Columns with 1 mm ≤ x ≤ 5 mm: 40 of them; 10 bins of 0.2 mm hold 4 rows each.
        let prof = mixing_profile(&c, &plate, 1, (1e-3, 5e-3), 0, (-1e-3, 1e-3, 10)).unwrap();
        assert!(prof.iter().all(|b| b.2 == 160));
        // The interface y = 0.1 mm halves bin 5 = [0, 0.2) mm; bins below are plate 0, above 1.
        let f: Vec<f64> = prof.iter().map(|b| b.1).collect();
        assert_eq!(f, [0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 1.0, 1.0, 1.0, 1.0]);
        close(prof[5].0, 1e-4, 1e-15, "boundary bin centre");
        // One bin of ten equally filled ones with f = 1/2 contributes 2·(1/2)·(1/10).
        close(mixing_index(&prof), 0.1, 1e-12, "sharp interface index");
        assert!(mixing_profile(&c, &plate, 2, (0.0, 1.0), 0, (0.0, 1.0, 4)).is_err());
        let mut bad = plate.clone();
        bad[7] = 2;
        assert!(mixing_profile(&c, &bad, 1, (0.0, 1.0), 0, (0.0, 1.0, 4)).is_err());
    }

    #[test]
    fn interleaved_plates_are_fully_mixed() {
        let c = plate_grid();
        let profile =
            |plate: &[u8]| mixing_profile(&c, plate, 1, (1e-3, 5e-3), 0, (-1e-3, 1e-3, 10));
        // Alternating by index: with 40 rows this alternates rows, so every bin is half/half.
        let alt: Vec<u8> = (0..c.len()).map(|i| (i % 2) as u8).collect();
        close(
            mixing_index(&profile(&alt).unwrap()),
            1.0,
            1e-12,
            "alternating index",
        );
        // Pseudo-random (Weyl sequence bit): f per bin of n = 160 deviates from 1/2 by
        // σ = 0.5/√n ≈ 0.04; the index loses 2|f − 1/2| per bin, so ≥ 1 − 3·2σ.
        let hash = |i: usize| ((i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 63) as u8;
        let rnd: Vec<u8> = (0..c.len()).map(hash).collect();
        let tol = 6.0 * 0.5 / 160f64.sqrt();
        close(
            mixing_index(&profile(&rnd).unwrap()),
            1.0,
            tol,
            "pseudo-random index",
        );
        assert_eq!(mixing_index(&[]), 0.0);
    }

    #[test]
    fn stirred_width_quantiles_per_side() {
        let (h, joint) = (1e-4, 1e-3); // m
        let c: Vec<[f64; 2]> = (-100..=100).map(|k| [0.0, joint + k as f64 * h]).collect();
        // Stirred from 3 mm on one side to 5 mm on the other, including one on the joint.
        let stirred = |k: i32| if (-30..=50).contains(&k) { 1e-2 } else { 1e-4 };
        let d: Vec<f64> = (-100..=100).map(stirred).collect();
        // Type-7 quantile of the evenly spaced |diff| = h, 2h, …, K·h is h·(1 + q·(K − 1)).
        let q7 = |k: f64, q: f64| h * (1.0 + q * (k - 1.0));
        let w = stirred_width(&c, &d, 1e-3, joint, 1, 1.0, 0.95).unwrap();
        close(w.advancing, q7(50.0, 0.95), 1e-9 * h, "advancing width");
        close(w.retreating, q7(30.0, 0.95), 1e-9 * h, "retreating width");
        let w = stirred_width(&c, &d, 1e-3, joint, 1, -1.0, 1.0).unwrap();
        close(w.advancing, 30.0 * h, 1e-9 * h, "advancing, sign -1, q 1");
        close(w.retreating, 50.0 * h, 1e-9 * h, "retreating, sign -1, q 1");
        let w = stirred_width(&c, &d, 1.0, joint, 1, 1.0, 0.95).unwrap();
        assert_eq!((w.advancing, w.retreating), (0.0, 0.0));
        let e = stirred_width(&c, &d, 1e-3, joint, 1, 1.0, 1.5).unwrap_err();
        assert_eq!(e.to_string(), "quantile 1.5 must be in [0, 1]");
        assert!(stirred_width(&c, &d, 1e-3, joint, 1, 0.0, 0.5).is_err());
        assert!(stirred_width(&c, &d, 1e-3, joint, 2, 1.0, 0.5).is_err());
    }

    #[test]
    fn temperature_peak_behind_on_advancing_side() {
        let pin = [5.5e-3, 2.5e-3, 0.5e-3];
        let hot = [pin[0] - 2e-3, pin[1] + 1e-3, pin[2]];
        let c = block::<3>(11); // automaton centres at (i + 1/2)·A
        let bump = |p: &[f64; 3]| (0..3).map(|k| (p[k] - hot[k]).powi(2)).sum::<f64>() / 2.25e-6;
        let t: Vec<f64> = c.iter().map(|p| 300.0 + 400.0 * (-bump(p)).exp()).collect();
        let peak = temperature_peak(&t, &c, pin).unwrap();
        close(peak.value, 700.0, 1e-9, "peak temperature, K");
        for k in 0..3 {
            close(peak.offset[k], hot[k] - pin[k], 1e-12, "peak offset, m");
            close(c[peak.index][k], hot[k], 1e-12, "peak automaton, m");
        }
        assert_eq!(side_of(peak.offset, 0, 1, 1.0), ("behind", "advancing"));
        assert_eq!(side_of(peak.offset, 0, 1, -1.0), ("behind", "retreating"));
        assert_eq!(side_of([1e-3, -1e-3], 0, 1, 1.0), ("front", "retreating"));
        assert_eq!(side_of([1e-3, -1e-3], 0, 2, 1.0), ("front", "undefined"));
        let empty = temperature_peak::<2>(&[], &[], [0.0; 2]);
        assert_eq!(empty, Err(MetricError::Empty("temperatures")));
        assert!(temperature_peak(&t[1..], &c, pin).is_err());
        let e = temperature_peak(&[300.0, f64::NAN], &[[0.0; 2]; 2], [0.0; 2]).unwrap_err();
        assert_eq!(e.to_string(), "temperatures[1] NaN K must be finite");
    }
}

mca_core::codec_struct!([] PathIntegrator { distances });
mca_core::codec_struct!([] SampledPath { interval, next, last, lengths });
mca_core::codec_struct!([] BondSeries { s, n });
