//! The pool's scatters: each thread adds the pairs' terms (the predictor's, the stresses', the
//! forces') to the automata it owns, in each automaton's pair order — bitwise the sequential
//! scatter and the gather, with the pairs read in streams instead of through the adjacency.
//!
//! The pairs (sorted by `(i, j)`) are cut into `parts` ranges of whole chunks; part `k` owns the
//! automata whose first pair (as the first automaton) lies in its range, a contiguous run of
//! automata. A pair of part `k` whose end belongs to another part is *foreign* at that end. For
//! an automaton of part `k` the terms in pair order are then: those of foreign pairs of lower
//! parts (`pre`, listed in pair order), those of part `k`'s own pairs (in the range's order), those
//! of foreign pairs of higher parts (`post`). Each part walks the three in turn and writes only
//! its automata: no two threads write the same element, and every sum is taken in the order of
//! the one-thread step (docs/theory.md §11). The lists are rebuilt when the pairs change (a
//! contact search, a renumbering, a restore); in a spatially ordered scene they hold the pairs
//! across a few planes.

use super::*;

/// The pairs and automata of each part, and the foreign terms each part adds before and after
/// its own.
#[derive(Default, Debug)]
pub(super) struct Split {
    /// What the split was built for: (pair list version, pairs, automata, parts).
    key: Option<(u64, usize, usize, usize)>,
    /// Pair ranges: `parts + 1` bounds, multiples of [`CHUNK`] but the last.
    pairs: Vec<usize>,
    /// Automaton ranges: `parts + 1` bounds.
    automata: Vec<usize>,
    /// The pairs with a foreign end, in pair order (each part's in its range: `foreign_bounds`).
    foreign: Vec<u32>,
    /// `parts + 1` bounds of each part's foreign pairs in `foreign`.
    foreign_bounds: Vec<usize>,
    /// Per part: `f << 1 | side` of the foreign terms from lower parts, in pair order (`f` the
    /// index in `foreign`).
    pre: Vec<Vec<u32>>,
    /// Per part: the same from higher parts.
    post: Vec<Vec<u32>>,
}

impl Split {
    /// Whether the split is current for the pair list `version` of `np` pairs, `n` automata and
    /// `parts` parts.
    pub(super) fn current(&self, version: u64, np: usize, n: usize, parts: usize) -> bool {
        self.key == Some((version, np, n, parts))
    }

    /// Build the split of `pairs` (sorted by `(i, j)`; `block_end` from [`pair_blocks`]) among
    /// `parts` parts, for the pair list `version`.
    pub(super) fn build<D: Dim>(
        &mut self,
        pairs: &[Pair<D>],
        block_end: &[u32],
        n: usize,
        parts: usize,
        version: u64,
    ) {
        let np = pairs.len();
        let parts = parts.max(1);
        self.pairs.clear();
        for k in 0..parts {
            self.pairs.push((k * np / parts) / CHUNK * CHUNK);
        }
        self.pairs.push(np);
        // Automaton a's first pair is `block_end[a − 1]` (the pairs of the automata before it).
        let first = |a: usize| if a == 0 { 0 } else { block_end[a - 1] as usize };
        self.automata.clear();
        self.automata.push(0);
        for k in 1..parts {
            let bound = self.pairs[k];
            let lo = *self.automata.last().unwrap_or(&0);
            // The first automaton (from `lo`) whose first pair lies at or after the bound.
            let (mut a, mut b) = (lo, n);
            while a < b {
                let m = (a + b) / 2;
                if first(m) < bound {
                    a = m + 1;
                } else {
                    b = m;
                }
            }
            self.automata.push(a);
        }
        self.automata.push(n);
        self.pre.resize_with(parts, Vec::new);
        self.post.resize_with(parts, Vec::new);
        for l in self.pre.iter_mut().chain(self.post.iter_mut()) {
            l.clear();
        }
        let owner = |e: usize, automata: &[usize]| automata[1..].partition_point(|&b| b <= e);
        self.foreign.clear();
        self.foreign_bounds.clear();
        self.foreign_bounds.push(0);
        let mut part = 0;
        for (m, p) in pairs.iter().enumerate() {
            while m >= self.pairs[part + 1] {
                part += 1;
                self.foreign_bounds.push(self.foreign.len());
            }
            let f = self.foreign.len() as u32;
            let mut foreign = false;
            for (e, side) in [(p.i as usize, 0u32), (p.j as usize, 1u32)] {
                let o = owner(e, &self.automata);
                if o > part {
                    self.pre[o].push(f << 1 | side);
                } else if o < part {
                    self.post[o].push(f << 1 | side);
                }
                foreign |= o != part;
            }
            if foreign {
                self.foreign.push(m as u32);
            }
        }
        while self.foreign_bounds.len() < parts + 1 {
            self.foreign_bounds.push(self.foreign.len());
        }
        self.key = Some((version, np, n, parts));
    }

    /// The number of parts.
    pub(super) fn parts(&self) -> usize {
        self.automata.len().saturating_sub(1)
    }

    /// Every term of part `k`'s automata, in each automaton's pair order: `visit(pair, side_j,
    /// local index of the automaton in the part)`.
    #[inline(always)]
    fn walk<D: Dim>(&self, k: usize, pairs: &[Pair<D>], mut visit: impl FnMut(usize, bool, usize)) {
        let (a0, a1) = (self.automata[k], self.automata[k + 1]);
        let end = |p: &Pair<D>, side_j: bool| if side_j { p.j } else { p.i } as usize;
        for &e in &self.pre[k] {
            let (m, side_j) = (self.foreign[(e >> 1) as usize] as usize, e & 1 == 1);
            visit(m, side_j, end(&pairs[m], side_j) - a0);
        }
        for (m, p) in pairs
            .iter()
            .enumerate()
            .take(self.pairs[k + 1])
            .skip(self.pairs[k])
        {
            let (i, j) = (p.i as usize, p.j as usize);
            if (a0..a1).contains(&i) {
                visit(m, false, i - a0);
            }
            if (a0..a1).contains(&j) {
                visit(m, true, j - a0);
            }
        }
        for &e in &self.post[k] {
            let (m, side_j) = (self.foreign[(e >> 1) as usize] as usize, e & 1 == 1);
            visit(m, side_j, end(&pairs[m], side_j) - a0);
        }
    }

    /// The bound of part `k` in each kind of array ([`Cut`]).
    fn bound(&self, by: By, k: usize) -> usize {
        match by {
            By::Automata => self.automata[k],
            By::Pairs => self.pairs[k],
            By::Chunks => self.pairs[k].div_ceil(CHUNK),
            By::Foreign => self.foreign_bounds[k],
        }
    }

    /// Run `body(k, data of part k)` for every part on the pool, `data` cut at the parts'
    /// bounds by recursive halving (`rayon::join`: nothing allocated).
    fn each_part<C: Cut>(&self, data: C, body: &(impl Fn(usize, C) + Sync)) {
        self.halve(0, self.parts(), data, body);
    }

    fn halve<C: Cut>(&self, k0: usize, k1: usize, data: C, body: &(impl Fn(usize, C) + Sync)) {
        if k1 - k0 <= 1 {
            if k1 > k0 {
                body(k0, data);
            }
            return;
        }
        let mid = (k0 + k1) / 2;
        let (l, r) = data.cut(self, k0, mid);
        rayon::join(
            || self.halve(k0, mid, l, body),
            || self.halve(mid, k1, r, body),
        );
    }
}

/// What an array is indexed by, for cutting it among the parts.
#[derive(Clone, Copy)]
enum By {
    Automata,
    Pairs,
    Chunks,
    Foreign,
}

/// Data that [`Split::each_part`] cuts among the parts: a slice indexed by automaton (an empty
/// one, a field not in use, stays empty), an [`Of`] slice indexed otherwise, or a pair of them.
trait Cut: Sized + Send {
    /// Cut at the bound of part `mid`, the data starting at part `k0`.
    fn cut(self, split: &Split, k0: usize, mid: usize) -> (Self, Self);
}

fn cut_slice<'a, T>(
    v: &'a mut [T],
    split: &Split,
    by: By,
    k0: usize,
    mid: usize,
) -> (&'a mut [T], &'a mut [T]) {
    if v.is_empty() {
        (v, &mut [])
    } else {
        v.split_at_mut(split.bound(by, mid) - split.bound(by, k0))
    }
}

impl<T: Send> Cut for &mut [T] {
    fn cut(self, split: &Split, k0: usize, mid: usize) -> (Self, Self) {
        cut_slice(self, split, By::Automata, k0, mid)
    }
}

/// A slice indexed by pair, chunk of pairs or foreign pair ([`By`]).
struct Of<'a, T>(By, &'a mut [T]);

impl<T: Send> Cut for Of<'_, T> {
    fn cut(self, split: &Split, k0: usize, mid: usize) -> (Self, Self) {
        let by = self.0;
        let (a, b) = cut_slice(self.1, split, by, k0, mid);
        (Of(by, a), Of(by, b))
    }
}

impl<A: Cut, B: Cut> Cut for (A, B) {
    fn cut(self, split: &Split, k0: usize, mid: usize) -> (Self, Self) {
        let (a0, a1) = self.0.cut(split, k0, mid);
        let (b0, b1) = self.1.cut(split, k0, mid);
        ((a0, b0), (a1, b1))
    }
}

impl<D: Dim> Simulation<D> {
    /// Whether the pool's scatters apply to this step (a pool, every pair computed, no
    /// finite-strain faces, the pairs sorted), with the split made current.
    pub(super) fn blocks_ready(&mut self, all: bool) -> bool {
        let Some(pool) = self.pool.as_ref() else {
            return false;
        };
        let (np, n) = (self.pair_list.pairs.len(), self.automata.x.len());
        if !all || self.faces.is_some() || self.ws.block_end.len() != n || np == 0 {
            return false;
        }
        let parts = pool.current_num_threads();
        let version = self.ws.list_version;
        if !self.ws.split.current(version, np, n, parts) {
            let (pairs, block_end) = (&self.pair_list.pairs, &self.ws.block_end);
            self.ws.split.build(pairs, block_end, n, parts, version);
        }
        true
    }

    /// The predictor's sums from the terms the geometry pass left (`ws.terms`), then each
    /// automaton's `Δσ_m` (as the lean gather).
    pub(super) fn scatter_predictor_blocks(&mut self) {
        let (coeffs, mat, vol) = (&self.coeffs, &self.automata.material, &self.automata.volume);
        let (split, terms, pairs) = (&self.ws.split, &self.ws.terms, &self.pair_list.pairs);
        let dsm = &mut self.automata.dsm[..];
        exec::run(&self.pool, || {
            split.each_part(dsm, &|k, dsm: &mut [f64]| {
                dsm.fill(0.0);
                split.walk(k, pairs, |m, side_j, a| dsm[a] += terms[m][side_j as usize]);
                let a0 = split.automata[k];
                for (a, d) in dsm.iter_mut().enumerate() {
                    *d = predictor_increment(coeffs, mat, vol, a0 + a, *d);
                }
            })
        });
    }

    /// The gather's forces and torques (`FORCE`) and homogenized stresses (`STRESS`), with the
    /// bonded weights of partly broken bonds (`PARTIAL`), by the pool's scatters: bitwise
    /// [`Self::gather`] without faces.
    pub(super) fn scatter_blocks<const FORCE: bool, const STRESS: bool, const PARTIAL: bool>(
        &mut self,
    ) {
        let (split, pairs, scratch) = (
            &self.ws.split,
            &self.pair_list.pairs,
            &self.pair_list.scratch,
        );
        let vol = &self.automata.volume;
        let f = &mut self.automata.f[..];
        let t = &mut self.automata.torque[..];
        let s = if STRESS {
            &mut self.automata.stress[..]
        } else {
            &mut [][..]
        };
        type Part<'a, D> = (
            (&'a mut [<D as Dim>::Vector], &'a mut [<D as Dim>::Angular]),
            &'a mut [Sym3],
        );
        exec::run(&self.pool, || {
            split.each_part(((f, t), s), &|k, ((f, t), s): Part<'_, D>| {
                if FORCE {
                    f.fill(D::zero());
                    t.fill(D::Angular::default());
                }
                if STRESS {
                    s.fill(Sym3::default());
                }
                split.walk(k, pairs, |m, side_j, a| {
                    let p = &pairs[m];
                    if p.kind != PairKind::Open {
                        side_terms::<D, FORCE, STRESS, PARTIAL>(
                            p,
                            scratch[m].fd,
                            side_j,
                            f,
                            t,
                            s,
                            a,
                        );
                    }
                });
                if STRESS {
                    let a0 = split.automata[k];
                    for (a, st) in s.iter_mut().enumerate() {
                        *st = homogenization::per_volume(*st, vol[a0 + a]);
                    }
                }
            })
        });
    }

    /// Each pair's dissipation this step (`motion.heat`, J), half to each of its automata's heat
    /// sources, by the pool's scatters: bitwise the sequential loop over the pairs.
    pub(super) fn scatter_heat_blocks(&mut self) {
        let Some(h) = self.heat.as_mut() else {
            return;
        };
        let (split, pairs, motion) = (
            &self.ws.split,
            &self.pair_list.pairs,
            &self.pair_list.motion,
        );
        let d = &mut h.dissipated[..];
        exec::run(&self.pool, || {
            split.each_part(d, &|k, d: &mut [f64]| {
                split.walk(k, pairs, |m, _, a| {
                    let heat = motion[m].heat;
                    if heat != 0.0 {
                        d[a] += 0.5 * heat;
                    }
                })
            })
        });
    }

    /// Step 5 on the pool by parts with the gather's scatter fused in, as the one-thread sweep
    /// fuses them: each part runs the law of its foreign pairs first (their new state copied
    /// out for the other parts); then, once every part has, it adds the foreign terms of lower
    /// parts, runs the law of its other pairs in order — each pair's terms scattered to its
    /// automata right after its update — and adds the foreign terms of higher parts. The energy
    /// sums are per chunk of pairs in pair order (`ws.sums3`), as the law pass's. `FORCE`,
    /// `STRESS`, `PARTIAL` as [`Self::gather`]; `lanes`: the bonded law in lanes where a batch
    /// has no foreign pair (with the per-pair kinematics where the scene reads them).
    pub(super) fn law_by_parts<const FORCE: bool, const STRESS: bool, const PARTIAL: bool>(
        &mut self,
        law: &LawSettings,
        lanes: bool,
    ) {
        let ctx = LawContext {
            x: &self.automata.x,
            periodic: self.periodic,
            coeffs: &self.coeffs,
            mat: &self.automata.material,
            w: &self.automata.w,
            mass: &self.automata.mass,
            law,
        };
        let (dsm, vol) = (&self.automata.dsm, &self.automata.volume);
        let Workspace {
            split,
            sums3,
            foreign_pairs,
            foreign_fd,
            foreign_energy,
            ..
        } = &mut self.ws;
        let split = &*split;
        let PairList {
            pairs,
            scratch,
            motion,
            ..
        } = &mut self.pair_list;
        let (np, nf) = (pairs.len(), split.foreign.len());
        let with_motion = !motion.is_empty();
        let lanes = D::LANES && lanes;
        sums3.clear();
        sums3.resize(np.div_ceil(CHUNK), [0.0; 3]);
        if let Some(p0) = pairs.first() {
            foreign_pairs.resize(nf, *p0);
        }
        foreign_fd.resize(nf, 0.0);
        foreign_energy.resize(nf, [0.0; 3]);
        let step = |p: &mut Pair<D>, s: &mut PairScratch, m: Option<&mut PairMotion<D>>| {
            let ds = [dsm[p.i as usize], dsm[p.j as usize]];
            match m {
                Some(m) => law_step::<D, true>(&ctx, p, s, Some(m), ds),
                None => law_step::<D, false>(&ctx, p, s, None, ds),
            }
        };
        type Range<'a, D> = (
            (Of<'a, Pair<D>>, Of<'a, PairScratch>),
            Of<'a, PairMotion<D>>,
        );
        // 1. Each part's foreign pairs.
        exec::run(&self.pool, || {
            split.each_part(
                (
                    (
                        (
                            Of(By::Pairs, &mut pairs[..]),
                            Of(By::Pairs, &mut scratch[..]),
                        ),
                        Of(By::Pairs, &mut motion[..]),
                    ),
                    (
                        (
                            Of(By::Foreign, &mut foreign_pairs[..]),
                            Of(By::Foreign, &mut foreign_fd[..]),
                        ),
                        Of(By::Foreign, &mut foreign_energy[..]),
                    ),
                ),
                &|k, (((pp, ps), pm), ((fp, ffd), fe)): (Range<'_, D>, _)| {
                    let (base, f0) = (split.pairs[k], split.foreign_bounds[k]);
                    for (l, &m) in split.foreign[f0..split.foreign_bounds[k + 1]]
                        .iter()
                        .enumerate()
                    {
                        let loc = m as usize - base;
                        let mo = if with_motion {
                            Some(&mut pm.1[loc])
                        } else {
                            None
                        };
                        fe.1[l] = step(&mut pp.1[loc], &mut ps.1[loc], mo);
                        fp.1[l] = pp.1[loc];
                        ffd.1[l] = ps.1[loc].fd;
                    }
                },
            )
        });
        let (fp, ffd, fe) = (&foreign_pairs[..], &foreign_fd[..], &foreign_energy[..]);
        let f = &mut self.automata.f[..];
        let t = &mut self.automata.torque[..];
        let st = if STRESS {
            &mut self.automata.stress[..]
        } else {
            &mut [][..]
        };
        type Own<'a, D> = (
            (&'a mut [<D as Dim>::Vector], &'a mut [<D as Dim>::Angular]),
            &'a mut [Sym3],
        );
        // 2. Every part's other pairs, with all the terms of its automata in pair order.
        exec::run(&self.pool, || {
            split.each_part(
                (
                    (
                        (
                            Of(By::Pairs, &mut pairs[..]),
                            Of(By::Pairs, &mut scratch[..]),
                        ),
                        Of(By::Pairs, &mut motion[..]),
                    ),
                    (Of(By::Chunks, &mut sums3[..]), ((f, t), st)),
                ),
                &|k, (((pp, ps), pm), (sums, ((f, t), st))): (Range<'_, D>, (_, Own<'_, D>))| {
                    let (pp, ps, pm, sums) = (pp.1, ps.1, pm.1, sums.1);
                    let (a0, a1) = (split.automata[k], split.automata[k + 1]);
                    let base = split.pairs[k];
                    if FORCE {
                        f.fill(D::zero());
                        t.fill(D::Angular::default());
                    }
                    if STRESS {
                        st.fill(Sym3::default());
                    }
                    let mut add = |p: &Pair<D>, fd: f64, side_j: bool, a: usize| {
                        if p.kind == PairKind::Open {
                            return;
                        }
                        side_terms::<D, FORCE, STRESS, PARTIAL>(p, fd, side_j, f, t, st, a);
                    };
                    let end = |p: &Pair<D>, side_j: bool| if side_j { p.j } else { p.i } as usize;
                    for &e in &split.pre[k] {
                        let (fi, side_j) = ((e >> 1) as usize, e & 1 == 1);
                        add(&fp[fi], ffd[fi], side_j, end(&fp[fi], side_j) - a0);
                    }
                    let own = |e: usize| (a0..a1).contains(&e);
                    let (mut fnext, fend) = (split.foreign_bounds[k], split.foreign_bounds[k + 1]);
                    const LW: usize = crate::exec::lanes::W;
                    let mut inp = crate::exec::lanes::Inputs::default();
                    for (c, acc) in sums.iter_mut().enumerate() {
                        let c0 = c * CHUNK;
                        let c1 = (c0 + CHUNK).min(pp.len());
                        let mut sum = [0.0; 3];
                        let mut plus = |o: [f64; 3]| {
                            sum[0] += o[0];
                            sum[1] += o[1];
                            sum[2] += o[2];
                        };
                        let (mut l, mut scalar_until) = (c0, c0);
                        while l < c1 {
                            let m = base + l;
                            if fnext < fend && split.foreign[fnext] as usize == m {
                                // Its law ran first; its terms to the automata this part owns.
                                plus(fe[fnext]);
                                let p = &pp[l];
                                if own(p.i as usize) {
                                    add(p, ps[l].fd, false, p.i as usize - a0);
                                }
                                if own(p.j as usize) {
                                    add(p, ps[l].fd, true, p.j as usize - a0);
                                }
                                fnext += 1;
                                l += 1;
                                continue;
                            }
                            let clear = fnext >= fend || split.foreign[fnext] as usize >= m + LW;
                            if lanes && l >= scalar_until && l + LW <= c1 && clear {
                                let (pb, sb) = (&mut pp[l..l + LW], &mut ps[l..l + LW]);
                                lane_inputs::<D, true>(&ctx, dsm, pb, sb, &mut inp);
                                if let Some(o) = crate::exec::lanes::bonded::<D>(
                                    pb,
                                    &inp,
                                    law,
                                    false,
                                    with_motion,
                                ) {
                                    for (q, s) in sb.iter_mut().enumerate() {
                                        s.fd = o.fd.0[q];
                                        if with_motion {
                                            pm[l + q] = lane_motion(&o, q);
                                        }
                                        plus([o.stored.0[q], o.damped.0[q], 0.0]);
                                    }
                                    for q in l..l + LW {
                                        let p = &pp[q];
                                        add(p, ps[q].fd, false, p.i as usize - a0);
                                        add(p, ps[q].fd, true, p.j as usize - a0);
                                    }
                                    l += LW;
                                    continue;
                                }
                                scalar_until = l + LW;
                            }
                            let mo = if with_motion { Some(&mut pm[l]) } else { None };
                            plus(step(&mut pp[l], &mut ps[l], mo));
                            let p = &pp[l];
                            add(p, ps[l].fd, false, p.i as usize - a0);
                            add(p, ps[l].fd, true, p.j as usize - a0);
                            l += 1;
                        }
                        *acc = sum;
                    }
                    for &e in &split.post[k] {
                        let (fi, side_j) = ((e >> 1) as usize, e & 1 == 1);
                        add(&fp[fi], ffd[fi], side_j, end(&fp[fi], side_j) - a0);
                    }
                    if STRESS {
                        for (a, s) in st.iter_mut().enumerate() {
                            *s = homogenization::per_volume(*s, vol[a0 + a]);
                        }
                    }
                },
            )
        });
    }
}

/// One side's terms of the gather for a pair (`FORCE`: force and torque, `STRESS`: `q S n ⊗ t`,
/// `PARTIAL`: the bonded weights), added to automaton `a`'s sums in `f`, `t`, `st` — the
/// operations of [`Simulation::gather`] without faces.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn side_terms<D: Dim, const FORCE: bool, const STRESS: bool, const PARTIAL: bool>(
    p: &Pair<D>,
    fd: f64,
    side_j: bool,
    f: &mut [D::Vector],
    t: &mut [D::Angular],
    st: &mut [Sym3],
    a: usize,
) {
    let (wn, wt) = if PARTIAL { p.weights() } else { (1.0, 1.0) };
    if FORCE {
        let tau = p.tau_mean() * (wt * p.area);
        let force = p.n * (wn * p.sigma_mean() * p.area + fd) + tau;
        let arm = D::cross_ab(&p.n, &tau);
        if side_j {
            f[a] -= force;
            t[a] += arm * p.q_ji() - p.moment;
        } else {
            f[a] += force;
            t[a] += arm * p.q_ij + p.moment;
        }
    }
    if STRESS {
        let (q, tr) = side_traction(p, side_j, wn, wt);
        homogenization::add_face::<D>(&mut st[a], q, p.area, &p.n, &tr);
    }
}

/// The correction and breaking pass by parts, with the force gather's scatter fused in (as the
/// one-thread sweep fuses them): each part corrects and checks its foreign pairs first (their
/// results kept for their chunks' sums and event lists, their state copied out for the other
/// parts), then — once every part has — adds the foreign force terms of lower parts, corrects,
/// checks and scatters its other pairs in order, and adds the foreign terms of higher parts.
/// Every chunk's sums and events come out in pair order, as the separate passes give them.
pub(super) struct FinishJob<'a, D: Dim> {
    pub split: &'a Split,
    pub pairs: &'a mut Vec<Pair<D>>,
    pub motion: &'a [PairMotion<D>],
    pub scratch: &'a [PairScratch],
    /// Per chunk: the correction's work taken back (J).
    pub backs: &'a mut Vec<f64>,
    /// Per chunk: breaking's results.
    pub outs: &'a mut Vec<BreakChunk>,
    pub foreign_pairs: &'a mut Vec<Pair<D>>,
    pub foreign_fd: &'a [f64],
    pub foreign_finish: &'a mut Vec<ForeignFinish>,
    pub f: &'a mut [D::Vector],
    pub torque: &'a mut [D::Angular],
    pub plastic: bool,
    pub fracture: bool,
}

impl<D: Dim> FinishJob<'_, D> {
    /// Run the pass: `correct(pair, its kinematics)` returns the correction's work taken back,
    /// `check(pair index, pair, chunk results)` breaks and welds.
    pub(super) fn run(
        self,
        pool: &Option<std::sync::Arc<rayon::ThreadPool>>,
        correct: &(impl Fn(&mut Pair<D>, &PairMotion<D>) -> Option<f64> + Sync),
        check: &(impl Fn(usize, &mut Pair<D>, &mut BreakChunk) + Sync),
    ) {
        let FinishJob {
            split,
            pairs,
            motion,
            scratch,
            backs,
            outs,
            foreign_pairs,
            foreign_fd,
            foreign_finish,
            f,
            torque,
            plastic,
            fracture,
        } = self;
        let (np, nf) = (pairs.len(), split.foreign.len());
        let nc = np.div_ceil(CHUNK);
        if plastic {
            backs.clear();
            backs.resize(nc, 0.0);
        }
        if fracture {
            outs.resize_with(nc, BreakChunk::default);
        }
        if let Some(p0) = pairs.first() {
            foreign_pairs.resize(nf, *p0);
        }
        foreign_finish.clear();
        foreign_finish.resize(nf, ForeignFinish::default());
        // One pair corrected and checked: the correction's work taken back (`None`: nothing
        // changed); with `tmp` (empty) its events and back terms alone.
        let one = |m: usize, p: &mut Pair<D>, out: &mut BreakChunk| -> Option<f64> {
            let back = if plastic {
                correct(p, &motion[m])
            } else {
                None
            };
            if fracture {
                check(m, p, out);
            }
            back
        };
        type ForeignPart<'a, D> = (Of<'a, Pair<D>>, (Of<'a, Pair<D>>, Of<'a, ForeignFinish>));
        // 1. Each part's foreign pairs.
        exec::run(pool, || {
            split.each_part(
                (
                    Of(By::Pairs, &mut pairs[..]),
                    (
                        Of(By::Foreign, &mut foreign_pairs[..]),
                        Of(By::Foreign, &mut foreign_finish[..]),
                    ),
                ),
                &|k, (pp, (fp, ff)): ForeignPart<'_, D>| {
                    let (base, f0) = (split.pairs[k], split.foreign_bounds[k]);
                    let mut tmp = BreakChunk::default();
                    for (l, &m) in split.foreign[f0..split.foreign_bounds[k + 1]]
                        .iter()
                        .enumerate()
                    {
                        let m = m as usize;
                        let p = &mut pp.1[m - base];
                        tmp.last = [0.0; 2];
                        tmp.broken = 0;
                        tmp.formed = 0;
                        tmp.events.clear();
                        // (+0 where nothing changed: adds nothing to a chunk sum, never −0.)
                        let back = one(m, p, &mut tmp).unwrap_or(0.0);
                        let mut events = [None; 2];
                        for (e, ev) in events.iter_mut().zip(&tmp.events) {
                            *e = Some(*ev);
                        }
                        ff.1[l] = ForeignFinish {
                            back: [back, tmp.last[0], tmp.last[1]],
                            events,
                            broken: tmp.broken,
                            formed: tmp.formed,
                        };
                        fp.1[l] = *p;
                    }
                },
            )
        });
        let (fp, ff) = (&foreign_pairs[..], &foreign_finish[..]);
        let backs_or_none = if plastic { &mut backs[..] } else { &mut [][..] };
        let outs_or_none = if fracture { &mut outs[..] } else { &mut [][..] };
        type Own<'a, D> = (&'a mut [<D as Dim>::Vector], &'a mut [<D as Dim>::Angular]);
        type Chunks<'a> = (Of<'a, f64>, Of<'a, BreakChunk>);
        // 2. Every part's other pairs, and every force term of its automata in pair order.
        exec::run(pool, || {
            split.each_part(
                (
                    Of(By::Pairs, &mut pairs[..]),
                    (
                        (Of(By::Chunks, backs_or_none), Of(By::Chunks, outs_or_none)),
                        (&mut f[..], &mut torque[..]),
                    ),
                ),
                &|k, (pp, ((bk, ob), (f, t))): (Of<'_, Pair<D>>, (Chunks<'_>, Own<'_, D>))| {
                    let (pp, bk, ob) = (pp.1, bk.1, ob.1);
                    let (a0, a1) = (split.automata[k], split.automata[k + 1]);
                    let base = split.pairs[k];
                    f.fill(D::zero());
                    t.fill(D::Angular::default());
                    let mut add = |p: &Pair<D>, fd: f64, side_j: bool, a: usize| {
                        if p.kind != PairKind::Open {
                            side_terms::<D, true, false, true>(p, fd, side_j, f, t, &mut [], a);
                        }
                    };
                    let end = |p: &Pair<D>, side_j: bool| if side_j { p.j } else { p.i } as usize;
                    for &e in &split.pre[k] {
                        let (fi, side_j) = ((e >> 1) as usize, e & 1 == 1);
                        add(&fp[fi], foreign_fd[fi], side_j, end(&fp[fi], side_j) - a0);
                    }
                    let own = |e: usize| (a0..a1).contains(&e);
                    let (mut fnext, fend) = (split.foreign_bounds[k], split.foreign_bounds[k + 1]);
                    let mut scratch_out = BreakChunk::default();
                    for c in 0..pp.len().div_ceil(CHUNK) {
                        let (c0, c1) = (c * CHUNK, ((c + 1) * CHUNK).min(pp.len()));
                        let out = match ob.get_mut(c) {
                            Some(o) => o,
                            None => &mut scratch_out,
                        };
                        out.back = 0.0;
                        out.broken = 0;
                        out.formed = 0;
                        out.events.clear();
                        let mut back = 0.0;
                        for l in c0..c1 {
                            let m = base + l;
                            if fnext < fend && split.foreign[fnext] as usize == m {
                                let r = &ff[fnext];
                                back += r.back[0];
                                if fracture {
                                    out.back += r.back[1];
                                    out.back -= r.back[2];
                                    out.broken += r.broken;
                                    out.formed += r.formed;
                                    out.events.extend(r.events.iter().flatten());
                                }
                                let p = &pp[l];
                                if own(p.i as usize) {
                                    add(p, scratch[m].fd, false, p.i as usize - a0);
                                }
                                if own(p.j as usize) {
                                    add(p, scratch[m].fd, true, p.j as usize - a0);
                                }
                                fnext += 1;
                                continue;
                            }
                            let p = &mut pp[l];
                            if let Some(b) = one(m, p, out) {
                                back += b;
                            }
                            let p = &pp[l];
                            add(p, scratch[m].fd, false, p.i as usize - a0);
                            add(p, scratch[m].fd, true, p.j as usize - a0);
                        }
                        if let Some(b) = bk.get_mut(c) {
                            *b = back;
                        }
                    }
                    for &e in &split.post[k] {
                        let (fi, side_j) = ((e >> 1) as usize, e & 1 == 1);
                        add(&fp[fi], foreign_fd[fi], side_j, end(&fp[fi], side_j) - a0);
                    }
                },
            )
        });
    }
}
