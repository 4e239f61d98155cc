//! The pool's step by parts: each thread runs the pairs of its range and adds their terms (the
//! predictor's, the stresses', the forces', the heat's) to the automata it owns, in each
//! automaton's pair order — bitwise the one-thread sweep, the pairs read in streams.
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
    /// Per part: `[f << 1 | side, automaton]` of the foreign terms from lower parts, in pair
    /// order (`f` the index in `foreign`; the automaton is the pair's end on that side, which
    /// the part owns — kept here, as the pair itself belongs to another part).
    pre: Vec<Vec<[u32; 2]>>,
    /// Per part: the same from higher parts.
    post: Vec<Vec<[u32; 2]>>,
    /// Per part: the automata it owns that are an end of a foreign pair (ascending) — their
    /// sums wait for the foreign pairs' law ([`Simulation::wave_by_parts`]).
    boundary: Vec<Vec<u32>>,
    /// Per automaton: whether it is in its part's `boundary`.
    edge: Vec<bool>,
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
        self.boundary.resize_with(parts, Vec::new);
        for l in self.pre.iter_mut().chain(self.post.iter_mut()) {
            l.clear();
        }
        for l in &mut self.boundary {
            l.clear();
        }
        self.edge.clear();
        self.edge.resize(n, false);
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
                    self.pre[o].push([f << 1 | side, e as u32]);
                } else if o < part {
                    self.post[o].push([f << 1 | side, e as u32]);
                }
                foreign |= o != part;
            }
            if foreign {
                self.foreign.push(m as u32);
                for e in [p.i as usize, p.j as usize] {
                    self.edge[e] = true;
                }
            }
        }
        for (k, b) in self.boundary.iter_mut().enumerate() {
            let (a0, a1) = (self.automata[k], self.automata[k + 1]);
            b.extend((a0..a1).filter(|&a| self.edge[a]).map(|a| a as u32));
        }
        while self.foreign_bounds.len() < parts + 1 {
            self.foreign_bounds.push(self.foreign.len());
        }
        self.key = Some((version, np, n, parts));
    }

    /// Part `k`'s foreign pairs (pair indices, ascending).
    pub(super) fn foreign_of(&self, k: usize) -> &[u32] {
        &self.foreign[self.foreign_bounds[k]..self.foreign_bounds[k + 1]]
    }

    /// The number of parts.
    pub(super) fn parts(&self) -> usize {
        self.automata.len().saturating_sub(1)
    }

    /// The bound of part `k` in each kind of array ([`Cut`]).
    fn bound(&self, by: By, k: usize) -> usize {
        match by {
            By::Automata => self.automata[k],
            By::Pairs => self.pairs[k],
            By::Chunks => self.pairs[k].div_ceil(CHUNK),
            By::Foreign => self.foreign_bounds[k],
            By::Parts => k,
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
    Parts,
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

    /// Steps 4–5 on the pool by parts, fused as the one-thread sweep fuses them
    /// ([`Self::wave_law`]), every sum in the one-thread order:
    ///
    /// 1. each part computes the geometry and predictor terms of its foreign pairs;
    /// 2. each part runs the one-thread wave over its range — the geometry just ahead of the law,
    ///    an owned automaton's `Δσ_m` finished once its terms are all in (the lower parts'
    ///    foreign terms first, its range's as the wave reaches them, the higher parts' after
    ///    the range's last pair), the law of each pair both of whose ends it owns with the
    ///    gather's terms scattered at once — but not to the ends of foreign pairs (the part's
    ///    `boundary`), and a chunk of pairs holding a foreign pair keeps its pairs' energies;
    /// 3. each part runs the law of its foreign pairs (both ends' `Δσ_m` are now final);
    /// 4. each part gathers its boundary automata's terms in pair order through the adjacency,
    ///    and sums the energies of its chunks that hold foreign pairs in pair order.
    ///
    /// Each pair's dissipation goes half to each of its automata's heat sources (J) the same
    /// way, where the scene keeps them.
    ///
    /// So every pair is read once by the geometry and the law together, as on one thread.
    /// `FORCE`, `STRESS`, `PARTIAL` as [`Self::gather`]; `lanes`: the bonded law in lanes where
    /// a batch has no foreign pair (with the per-pair kinematics where the scene reads them).
    pub(super) fn wave_by_parts<const FORCE: bool, const STRESS: bool, const PARTIAL: bool>(
        &mut self,
        law: &LawSettings,
        lanes: bool,
    ) {
        if self.periodic.iter().all(Option::is_none) {
            self.wave_by_parts_in::<FORCE, STRESS, PARTIAL, false>(law, lanes)
        } else {
            self.wave_by_parts_in::<FORCE, STRESS, PARTIAL, true>(law, lanes)
        }
    }

    /// [`Self::wave_by_parts`] with (`PER`) or without periodic axes.
    fn wave_by_parts_in<
        const FORCE: bool,
        const STRESS: bool,
        const PARTIAL: bool,
        const PER: bool,
    >(
        &mut self,
        law: &LawSettings,
        lanes: bool,
    ) {
        let per = self.periodic;
        let (x, w, mass) = (&self.automata.x, &self.automata.w, &self.automata.mass);
        let (diam, vol) = (&self.automata.diameter, &self.automata.volume);
        let (coeffs, mat) = (&self.coeffs, &self.automata.material);
        let ctx = LawContext {
            x,
            periodic: per,
            coeffs,
            mat,
            w,
            mass,
            law,
        };
        let Workspace {
            split,
            sums3,
            foreign_fd,
            foreign_energy,
            foreign_terms,
            deferred,
            block_end,
            ..
        } = &mut self.ws;
        let (split, block_end) = (&*split, &block_end[..]);
        let PairList {
            pairs,
            scratch,
            motion,
            adj,
            adj_start,
            ..
        } = &mut self.pair_list;
        let (adj, adj_start) = (&adj[..], &adj_start[..]);
        let (np, nf) = (pairs.len(), split.foreign.len());
        let with_motion = !motion.is_empty();
        let lanes = D::LANES && lanes;
        sums3.clear();
        sums3.resize(np.div_ceil(CHUNK), [0.0; 3]);
        foreign_fd.resize(nf, 0.0);
        foreign_energy.resize(nf, [0.0; 3]);
        foreign_terms.resize(nf, [0.0; 2]);
        deferred.resize_with(split.parts(), Vec::new);
        // 1. Each part's foreign pairs' geometry and predictor terms.
        exec::run(&self.pool, || {
            split.each_part(
                (
                    (
                        Of(By::Pairs, &mut pairs[..]),
                        Of(By::Pairs, &mut scratch[..]),
                    ),
                    Of(By::Foreign, &mut foreign_terms[..]),
                ),
                &|k, ((pp, ps), ft): ((Of<'_, Pair<D>>, Of<'_, PairScratch>), Of<'_, _>)| {
                    let base = split.pairs[k];
                    for (l, &m) in split.foreign_of(k).iter().enumerate() {
                        let (p, s) = (&mut pp.1[m as usize - base], &mut ps.1[m as usize - base]);
                        pair_geometry(&per, x, diam, p, s);
                        ft.1[l] = predictor_terms(p, s.r1);
                    }
                },
            )
        });
        let ft = &foreign_terms[..];
        let wave_in = WaveInputs {
            per: &per,
            x,
            diam,
            coeffs,
            mat,
            vol,
            block_end,
        };
        let dsm = &mut self.automata.dsm[..];
        let f = &mut self.automata.f[..];
        let t = &mut self.automata.torque[..];
        let st = if STRESS {
            &mut self.automata.stress[..]
        } else {
            &mut [][..]
        };
        // Each pair's dissipation, half to each automaton's heat source (J), where kept.
        let heat = match self.heat.as_mut() {
            Some(h) => &mut h.dissipated[..],
            None => &mut [][..],
        };
        type Own<'a, D> = (
            (&'a mut [f64], &'a mut [f64]),
            (
                (&'a mut [<D as Dim>::Vector], &'a mut [<D as Dim>::Angular]),
                &'a mut [Sym3],
            ),
        );
        type Kept<'a> = (Of<'a, [f64; 3]>, Of<'a, Vec<[f64; 3]>>);
        // 2. Every part's wave over its range.
        exec::run(&self.pool, || {
            split.each_part(
                (
                    range(pairs, scratch, motion),
                    (
                        (
                            Of(By::Chunks, &mut sums3[..]),
                            Of(By::Parts, &mut deferred[..]),
                        ),
                        (
                            (dsm, &mut heat[..]),
                            ((&mut f[..], &mut t[..]), &mut st[..]),
                        ),
                    ),
                ),
                &|k,
                  (((pp, ps), pm), ((sums, kept), ((dsm, hd), ((f, t), st)))): (
                    Range<'_, D>,
                    (Kept<'_>, Own<'_, D>),
                )| {
                    let (pp, ps, pm, sums) = (pp.1, ps.1, pm.1, sums.1);
                    let kept = &mut kept.1[0];
                    kept.clear();
                    let (a0, base, plen) = (split.automata[k], split.pairs[k], pp.len());
                    let (edge, foreign) = (&split.edge[..], split.foreign_of(k));
                    dsm.fill(0.0);
                    if FORCE {
                        f.fill(D::zero());
                        t.fill(D::Angular::default());
                    }
                    if STRESS {
                        st.fill(Sym3::default());
                    }
                    for &[e, a] in &split.pre[k] {
                        dsm[a as usize - a0] += ft[(e >> 1) as usize][(e & 1) as usize];
                    }
                    let mut wave = Wave::new(split, k, ft);
                    // A pair's heat to its ends but the boundary automata.
                    let warm = |p: &Pair<D>, m: &PairMotion<D>, hd: &mut [f64]| {
                        if !hd.is_empty() && m.heat != 0.0 {
                            for e in [p.i as usize, p.j as usize] {
                                if !edge[e] {
                                    hd[e - a0] += 0.5 * m.heat;
                                }
                            }
                        }
                    };
                    // The gather's terms of a pair to its ends but the boundary automata.
                    let add = |p: &Pair<D>,
                               fd: f64,
                               f: &mut [D::Vector],
                               t: &mut [D::Angular],
                               st: &mut [Sym3]| {
                        if p.kind == PairKind::Open {
                            return;
                        }
                        if !edge[p.i as usize] && !edge[p.j as usize] {
                            return scatter_pair::<D, FORCE, STRESS, PARTIAL, false>(
                                p, fd, &p.n, f, t, st, a0,
                            );
                        }
                        for (side_j, e) in [(false, p.i as usize), (true, p.j as usize)] {
                            if !edge[e] {
                                side_terms::<D, FORCE, STRESS, PARTIAL>(
                                    p,
                                    fd,
                                    side_j,
                                    f,
                                    t,
                                    st,
                                    e - a0,
                                );
                            }
                        }
                    };
                    // The local pair up to which the geometry must have run for the law of
                    // pair `l`: both its ends finished.
                    let need = |p: &Pair<D>, l: usize| {
                        ((block_end[p.j as usize] as usize).max(base + l + 1) - base).min(plen)
                    };
                    const LW: usize = crate::exec::lanes::W;
                    let mut inp = crate::exec::lanes::Inputs::default();
                    // The next foreign pair (local index; `usize::MAX`: none left).
                    let next = |fnext: usize| {
                        foreign
                            .get(fnext)
                            .map_or(usize::MAX, |&m| m as usize - base)
                    };
                    let (mut fnext, mut nf) = (0, next(0));
                    for (c, acc) in sums.iter_mut().enumerate() {
                        let (c0, c1) = (c * CHUNK, ((c + 1) * CHUNK).min(plen));
                        // A chunk with a foreign pair keeps its pairs' energies for step 4.
                        let keep = nf < c1;
                        let mut sum = [0.0; 3];
                        let mut plus = |o: [f64; 3], kept: &mut Vec<[f64; 3]>| {
                            sum[0] += o[0];
                            sum[1] += o[1];
                            sum[2] += o[2];
                            if keep {
                                kept.push(o);
                            }
                        };
                        let (mut l, mut scalar_until) = (c0, c0);
                        while l < c1 {
                            if nf == l {
                                // Its law in step 3.
                                fnext += 1;
                                nf = next(fnext);
                                l += 1;
                                continue;
                            }
                            if lanes && l >= scalar_until && l + LW <= c1 && nf >= l + LW {
                                let mut upto = 0;
                                for (q, p) in pp[l..l + LW].iter().enumerate() {
                                    upto = upto.max(need(p, l + q));
                                }
                                wave.advance::<D, PER>(upto, &wave_in, pp, ps, dsm);
                                let (pb, sb) = (&mut pp[l..l + LW], &mut ps[l..l + LW]);
                                lane_inputs::<D, PER>(&ctx, dsm, a0, pb, sb, &mut inp);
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
                                        plus([o.stored.0[q], o.damped.0[q], 0.0], kept);
                                    }
                                    for q in l..l + LW {
                                        add(&pp[q], ps[q].fd, f, t, st);
                                        if with_motion {
                                            warm(&pp[q], &pm[q], hd);
                                        }
                                    }
                                    l += LW;
                                    continue;
                                }
                                scalar_until = l + LW;
                            }
                            wave.advance::<D, PER>(need(&pp[l], l), &wave_in, pp, ps, dsm);
                            let (p, s) = (&mut pp[l], &mut ps[l]);
                            let ds = [dsm[p.i as usize - a0], dsm[p.j as usize - a0]];
                            let o = if with_motion {
                                law_step::<D, true>(&ctx, p, s, Some(&mut pm[l]), ds)
                            } else {
                                law_step::<D, false>(&ctx, p, s, None, ds)
                            };
                            plus(o, kept);
                            add(&pp[l], ps[l].fd, f, t, st);
                            if with_motion {
                                warm(&pp[l], &pm[l], hd);
                            }
                            l += 1;
                        }
                        *acc = sum;
                    }
                    // Every automaton of the part finished (the other parts' foreign pairs
                    // read them).
                    wave.advance::<D, PER>(plen, &wave_in, pp, ps, dsm);
                    if STRESS {
                        for (a, s) in st.iter_mut().enumerate() {
                            if !edge[a0 + a] {
                                *s = homogenization::per_volume(*s, vol[a0 + a]);
                            }
                        }
                    }
                },
            )
        });
        let dsm = &self.automata.dsm[..];
        let step = |p: &mut Pair<D>, s: &mut PairScratch, m: Option<&mut PairMotion<D>>| {
            let ds = [dsm[p.i as usize], dsm[p.j as usize]];
            match m {
                Some(m) => law_step::<D, true>(&ctx, p, s, Some(m), ds),
                None => law_step::<D, false>(&ctx, p, s, None, ds),
            }
        };
        type Results<'a> = (Of<'a, f64>, Of<'a, [f64; 3]>);
        // 3. Each part's foreign pairs' law.
        exec::run(&self.pool, || {
            split.each_part(
                (
                    range(pairs, scratch, motion),
                    (
                        Of(By::Foreign, &mut foreign_fd[..]),
                        Of(By::Foreign, &mut foreign_energy[..]),
                    ),
                ),
                &|k, (((pp, ps), pm), (ffd, fe)): (Range<'_, D>, Results<'_>)| {
                    let base = split.pairs[k];
                    for (l, &m) in split.foreign_of(k).iter().enumerate() {
                        let loc = m as usize - base;
                        let mo = if with_motion {
                            Some(&mut pm.1[loc])
                        } else {
                            None
                        };
                        fe.1[l] = step(&mut pp.1[loc], &mut ps.1[loc], mo);
                        ffd.1[l] = ps.1[loc].fd;
                    }
                },
            )
        });
        let (pairs, scratch, motion) = (&pairs[..], &scratch[..], &motion[..]);
        let (fe, kept) = (&foreign_energy[..], &deferred[..]);
        type Sums<'a, D> = (
            Of<'a, [f64; 3]>,
            (
                (
                    (&'a mut [<D as Dim>::Vector], &'a mut [<D as Dim>::Angular]),
                    &'a mut [Sym3],
                ),
                &'a mut [f64],
            ),
        );
        // 4. Each part's boundary automata and kept chunks.
        exec::run(&self.pool, || {
            split.each_part(
                (
                    Of(By::Chunks, &mut sums3[..]),
                    (((&mut f[..], &mut t[..]), &mut st[..]), &mut heat[..]),
                ),
                &|k, (sums, (((f, t), st), hd)): Sums<'_, D>| {
                    let a0 = split.automata[k];
                    for &a in &split.boundary[k] {
                        let (a, local) = (a as usize, a as usize - a0);
                        if FORCE {
                            f[local] = D::zero();
                            t[local] = D::Angular::default();
                        }
                        if STRESS {
                            st[local] = Sym3::default();
                        }
                        for &e in &adj[adj_start[a] as usize..adj_start[a + 1] as usize] {
                            let (m, side_j) = ((e >> 1) as usize, e & 1 == 1);
                            let p = &pairs[m];
                            if !hd.is_empty() && motion[m].heat != 0.0 {
                                hd[local] += 0.5 * motion[m].heat;
                            }
                            if p.kind != PairKind::Open {
                                side_terms::<D, FORCE, STRESS, PARTIAL>(
                                    p,
                                    scratch[m].fd,
                                    side_j,
                                    f,
                                    t,
                                    st,
                                    local,
                                );
                            }
                        }
                        if STRESS {
                            st[local] = homogenization::per_volume(st[local], vol[a]);
                        }
                    }
                    let (base, plen) = (split.pairs[k], split.pairs[k + 1] - split.pairs[k]);
                    let (f0, foreign) = (split.foreign_bounds[k], split.foreign_of(k));
                    let (mut fnext, mut next_kept) = (0, kept[k].iter());
                    for (c, acc) in sums.1.iter_mut().enumerate() {
                        let (c0, c1) = (c * CHUNK, ((c + 1) * CHUNK).min(plen));
                        let next = |fnext: usize| {
                            foreign
                                .get(fnext)
                                .map_or(usize::MAX, |&m| m as usize - base)
                        };
                        if next(fnext) >= c1 {
                            continue;
                        }
                        let mut sum = [0.0; 3];
                        for l in c0..c1 {
                            let o = if next(fnext) == l {
                                fnext += 1;
                                fe[f0 + fnext - 1]
                            } else {
                                next_kept.next().copied().unwrap_or_default()
                            };
                            sum[0] += o[0];
                            sum[1] += o[1];
                            sum[2] += o[2];
                        }
                        *acc = sum;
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
                    let add = |p: &Pair<D>,
                               fd: f64,
                               side_j: bool,
                               a: usize,
                               f: &mut [D::Vector],
                               t: &mut [D::Angular]| {
                        if p.kind != PairKind::Open {
                            side_terms::<D, true, false, true>(p, fd, side_j, f, t, &mut [], a);
                        }
                    };
                    for &[e, a] in &split.pre[k] {
                        let (fi, side_j) = ((e >> 1) as usize, e & 1 == 1);
                        add(&fp[fi], foreign_fd[fi], side_j, a as usize - a0, f, t);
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
                                    add(p, scratch[m].fd, false, p.i as usize - a0, f, t);
                                }
                                if own(p.j as usize) {
                                    add(p, scratch[m].fd, true, p.j as usize - a0, f, t);
                                }
                                fnext += 1;
                                continue;
                            }
                            let p = &mut pp[l];
                            if let Some(b) = one(m, p, out) {
                                back += b;
                            }
                            let p = &pp[l];
                            if p.kind != PairKind::Open {
                                // (Both ends this part's: the two sides' terms at once.)
                                scatter_pair::<D, true, false, true, false>(
                                    p,
                                    scratch[m].fd,
                                    &p.n,
                                    f,
                                    t,
                                    &mut [],
                                    a0,
                                );
                            }
                        }
                        if let Some(b) = bk.get_mut(c) {
                            *b = back;
                        }
                    }
                    for &[e, a] in &split.post[k] {
                        let (fi, side_j) = ((e >> 1) as usize, e & 1 == 1);
                        add(&fp[fi], foreign_fd[fi], side_j, a as usize - a0, f, t);
                    }
                },
            )
        });
    }
}

/// The pairs, their scratch and their kinematics, cut among the parts by pair.
type Range<'a, D> = (
    (Of<'a, Pair<D>>, Of<'a, PairScratch>),
    Of<'a, PairMotion<D>>,
);

/// [`Range`] of the whole pair list.
fn range<'a, D: Dim>(
    pairs: &'a mut [Pair<D>],
    scratch: &'a mut [PairScratch],
    motion: &'a mut [PairMotion<D>],
) -> Range<'a, D> {
    (
        (Of(By::Pairs, pairs), Of(By::Pairs, scratch)),
        Of(By::Pairs, motion),
    )
}

/// What a part's wave reads besides its own pairs: positions (m), diameters (m), the law's
/// coefficients and volumes (m³) for the predictor, the pairs' blocks.
struct WaveInputs<'a, D: Dim> {
    per: &'a [Option<PeriodicAxis>; 3],
    x: &'a [D::Vector],
    diam: &'a [f64],
    coeffs: &'a [LawCoefficients],
    mat: &'a [u16],
    vol: &'a [f64],
    block_end: &'a [u32],
}

/// A part's geometry and predictor wave ([`Simulation::wave_by_parts`], step 2): the part's
/// automata `a0..a1`, its first pair `base`, its foreign pairs and their predictor terms (m³),
/// the higher parts' terms of its automata; the next pair of its range for the geometry (local
/// index), the next of its foreign pairs the geometry reaches (index, local pair), the next
/// automaton to finish,
/// the geometry's position when the automata were last finished, whether the higher parts'
/// terms are in.
struct Wave<'s> {
    a0: usize,
    a1: usize,
    base: usize,
    foreign: &'s [u32],
    terms: &'s [[f64; 2]],
    all_terms: &'s [[f64; 2]],
    post: &'s [[u32; 2]],
    g: usize,
    fg: usize,
    nf: usize,
    fin: usize,
    g_fin: usize,
    post_in: bool,
}

impl<'s> Wave<'s> {
    /// Part `k`'s wave at the start of its range, the foreign pairs' terms `terms` (all parts').
    fn new(split: &'s Split, k: usize, terms: &'s [[f64; 2]]) -> Self {
        let (f0, f1) = (split.foreign_bounds[k], split.foreign_bounds[k + 1]);
        Wave {
            a0: split.automata[k],
            a1: split.automata[k + 1],
            base: split.pairs[k],
            foreign: &split.foreign[f0..f1],
            terms: &terms[f0..f1],
            all_terms: terms,
            post: &split.post[k],
            g: 0,
            fg: 0,
            nf: split.foreign[f0..f1]
                .first()
                .map_or(usize::MAX, |&m| m as usize - split.pairs[k]),
            fin: split.automata[k],
            g_fin: usize::MAX,
            post_in: false,
        }
    }

    /// The geometry of the part's pairs up to local pair `need` (and a little beyond: batches
    /// of active pairs in lanes), their predictor terms added to the owned automata's sums
    /// `dsm` (`dsm[0]` the part's first automaton's) in pair order — a foreign pair's from step
    /// 1 —, the higher parts' terms once the range is done, and every automaton whose terms are
    /// all in finished (`Δσ_m`, Pa): the operations of [`geometry_until`] and `wave_law`.
    #[inline(always)]
    fn advance<D: Dim, const PER: bool>(
        &mut self,
        need: usize,
        w: &WaveInputs<'_, D>,
        pp: &mut [Pair<D>],
        ps: &mut [PairScratch],
        dsm: &mut [f64],
    ) {
        const LW: usize = crate::exec::lanes::W;
        let (a0, a1, base) = (self.a0, self.a1, self.base);
        let own = |e: usize| (a0..a1).contains(&e);
        while self.g < need {
            let l = self.g;
            for p in pp.iter().skip(l + PREFETCH_PAIRS).take(LW) {
                prefetch_pair(p);
            }
            let nf = self.nf;
            if nf == l {
                // Its geometry ran in step 1: its terms to the ends this part owns.
                let (p, tm) = (&pp[l], self.terms[self.fg]);
                let (i, j) = (p.i as usize, p.j as usize);
                if own(i) {
                    dsm[i - a0] += tm[0];
                }
                if own(j) {
                    dsm[j - a0] += tm[1];
                }
                self.fg += 1;
                self.nf = self
                    .foreign
                    .get(self.fg)
                    .map_or(usize::MAX, |&m| m as usize - base);
                self.g += 1;
                continue;
            }
            if l + LW <= pp.len()
                && nf >= l + LW
                && pp[l..l + LW].iter().all(|p| p.kind != PairKind::Open)
            {
                let (r1, t0, t1) = geometry_batch::<D, PER>(w.per, w.x, &pp[l..l + LW]);
                for q in 0..LW {
                    let p = &pp[l + q];
                    ps[l + q].r1 = r1.0[q];
                    dsm[p.i as usize - a0] += t0.0[q];
                    dsm[p.j as usize - a0] += t1.0[q];
                }
                self.g += LW;
            } else {
                let (p, s) = (&mut pp[l], &mut ps[l]);
                pair_geometry(w.per, w.x, w.diam, p, s);
                if p.kind != PairKind::Open {
                    let tm = predictor_terms(p, s.r1);
                    dsm[p.i as usize - a0] += tm[0];
                    dsm[p.j as usize - a0] += tm[1];
                }
                self.g += 1;
            }
        }
        if self.g == self.g_fin {
            return;
        }
        self.g_fin = self.g;
        if self.g >= pp.len() && !self.post_in {
            for &[e, a] in self.post {
                dsm[a as usize - a0] += self.all_terms[(e >> 1) as usize][(e & 1) as usize];
            }
            self.post_in = true;
        }
        while self.fin < a1 && (self.post_in || w.block_end[self.fin] as usize <= base + self.g) {
            let a = self.fin;
            dsm[a - a0] = predictor_increment(w.coeffs, w.mat, w.vol, a, dsm[a - a0]);
            self.fin += 1;
        }
    }
}
