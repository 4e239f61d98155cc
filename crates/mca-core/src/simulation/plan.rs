//! The execution plan of a time step: *how* the stages run, chosen once from the scene and the
//! settings ([`Simulation::plan`]), printable, and overridable for tests and benchmarks
//! ([`Simulation::set_plan`]). Every plan gives bitwise the same state (docs/theory.md §11, the
//! determinism contract); plans differ in speed only.

use super::*;

/// How the loops of a step run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Exec {
    /// One thread, the pairs read once per step: their geometry and mean-stress predictor run
    /// just ahead of the pair law in one sweep, which scatters each pair's gather terms to its
    /// two automata right after its update; with plasticity or fracture a second sweep corrects
    /// the pairs, breaks and welds bonds and scatters the forces. Needs the pairs sorted by
    /// `(i, j)` (always, unless a caller broke it) and every pair computed (no automaton
    /// asleep); a step that has not both runs the geometry scatter and the separate law pass.
    /// Scenes with finite-strain faces fuse only the second sweep.
    Fused,
    /// One thread, each stage a pass of its own (geometry with the predictor scattered, the
    /// law, the gathers, the correction and breaking, the force gather).
    Passes,
    /// The simulation's rayon pool (`Settings::parallelism = Threads(n)`): each stage a
    /// parallel pass over fixed chunks. With every pair computed and no finite-strain faces the
    /// pairs are cut into one range per thread, each owning the automata whose pairs start in
    /// it: each part runs the one-thread sweep over its range (geometry, predictor, law and
    /// the gather's scatter in one pass), then the correction with breaking and the force
    /// scatter in another (`simulation/blocks.rs`) — each automaton's sums in its pair order,
    /// the pairs with an end in another part apart; otherwise every automaton gathers its own
    /// pairs in adjacency order. Bitwise the one-thread plans either way.
    Pool,
}

/// When the automata's homogenized stresses are computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stresses {
    /// Every step (scenes whose step reads them: plasticity, fracture, finite-strain faces,
    /// sleeping regions).
    Eager,
    /// When read ([`Simulation::stresses`]), from the pairs' state, by the gather's operations
    /// in its order: only where nothing in the step reads them (elastic scenes without faces or
    /// sleeping regions).
    OnDemand,
}

/// Which execution of the pair law runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernel {
    /// Batches of [`crate::exec::lanes::W`] bonded pairs at once in vector lanes (3D), bitwise
    /// the scalar law, with the per-pair kinematics where plasticity, fracture or heat sources
    /// read them; a batch with a contact, a partly broken bond or a large angle runs the scalar
    /// law.
    Lanes,
    /// Pair by pair.
    Scalar,
}

/// How a time step runs: the loops ([`Exec`]), the stresses ([`Stresses`]) and the pair law's
/// execution ([`Kernel`]). [`Simulation::plan`] gives the one the step uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StepPlan {
    /// How the loops run.
    pub exec: Exec,
    /// When the stresses are computed.
    pub stresses: Stresses,
    /// Which execution of the pair law runs.
    pub kernel: Kernel,
}

impl std::fmt::Display for StepPlan {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let exec = match self.exec {
            Exec::Fused => "one thread, fused sweeps",
            Exec::Passes => "one thread, separate passes",
            Exec::Pool => "thread pool, parallel passes by parts",
        };
        let stresses = match self.stresses {
            Stresses::Eager => "stresses every step",
            Stresses::OnDemand => "stresses on demand",
        };
        match self.kernel {
            Kernel::Lanes => write!(
                f,
                "{exec}; {stresses}; pair law in lanes of 8 ({})",
                crate::exec::Isa::detected().name()
            ),
            Kernel::Scalar => write!(f, "{exec}; {stresses}; pair law pair by pair"),
        }
    }
}

/// What one step's stages do: the plan with this step's state (sleepers, the pairs' order)
/// decided once, so that no stage tests the scene or the settings.
#[derive(Clone, Copy, Debug)]
pub(super) struct Route {
    /// The stages run on the pool.
    pub par: bool,
    /// Finite-strain faces.
    pub faces: bool,
    /// No plasticity and no fracture: the forces follow the law directly.
    pub elastic: bool,
    /// The stresses are left to be computed when read.
    pub on_demand: bool,
    /// One thread, no faces: the geometry pass scatters each pair's predictor terms.
    pub scatter_predictor: bool,
    /// The pool without faces or sleepers: the geometry pass leaves each pair's two predictor
    /// terms in the workspace (16 B per pair for the predictor's gather).
    pub lean: bool,
    /// The fused law sweep (`wave_law`): geometry, predictor, law and scatter in one pass.
    pub wave: bool,
    /// Finite-strain faces, one thread, plasticity or fracture: the face law scatters the
    /// stresses.
    pub face_scatter: bool,
    /// The correction and breaking pass also scatters the forces.
    pub fuse_finish: bool,
    /// The lane kernel of the bonded law.
    pub lanes: bool,
    /// Plane strain's σ_zz set in the division of the scattered stresses by Ω.
    pub zz_now: bool,
    /// The pool's step by parts (`blocks.rs`: the geometry, predictor, law, gather and heat
    /// scatters in one sweep per part, `wave_by_parts`): `lean` with the pairs sorted (set by
    /// the force half once the split is current).
    pub blocks: bool,
}

impl<D: Dim> Simulation<D> {
    /// The plan the scene and the settings call for: the fastest that applies.
    fn auto_plan(&self) -> StepPlan {
        StepPlan {
            exec: if self.pool.is_some() {
                Exec::Pool
            } else {
                Exec::Fused
            },
            stresses: if self.on_demand_allowed() {
                Stresses::OnDemand
            } else {
                Stresses::Eager
            },
            kernel: if self.lanes_allowed() && crate::exec::lanes::enabled() {
                Kernel::Lanes
            } else {
                Kernel::Scalar
            },
        }
    }

    /// Nothing in the step reads the stresses: elastic, no faces, no sleeping regions.
    fn on_demand_allowed(&self) -> bool {
        self.plastic.is_none() && !self.fracture && self.faces.is_none() && self.sleep.is_none()
    }

    /// The lane kernel applies: the dimension has it (the kernel gives the per-pair kinematics
    /// that plasticity, fracture and heat sources read, and leaves partly broken bonds, contacts
    /// and large turns to the scalar law).
    fn lanes_allowed(&self) -> bool {
        D::LANES
    }

    /// The plan the step runs: the one set by [`Self::set_plan`], or else the fastest the
    /// scene and the settings allow. A set plan follows the scene: a choice that stops
    /// applying (the lane kernel once [`Self::enable_heat_sources`] asks for per-pair
    /// kinematics) falls back to the one that does — the state is bitwise the same either way.
    pub fn plan(&self) -> StepPlan {
        let mut p = self.plan_override.unwrap_or_else(|| self.auto_plan());
        if p.stresses == Stresses::OnDemand && !self.on_demand_allowed() {
            p.stresses = Stresses::Eager;
        }
        if p.kernel == Kernel::Lanes && !self.lanes_allowed() {
            p.kernel = Kernel::Scalar;
        }
        p
    }

    /// Run the step by `plan` instead of the automatic choice (to compare executions in tests
    /// and benchmarks: every plan gives bitwise the same state). Refused when the simulation
    /// cannot run it: [`Exec::Pool`] without a pool or a one-thread plan with one (set the
    /// pool with [`Self::set_parallelism`], which returns to the automatic plan), stresses on
    /// demand where the step reads them, the lane kernel where the law has none.
    pub fn set_plan(&mut self, plan: StepPlan) -> Result<()> {
        let pool = self.pool.is_some();
        if (plan.exec == Exec::Pool) != pool {
            return Err(McaError::Invalid(format!(
                "plan {plan}: the simulation runs {} (Settings::parallelism)",
                if pool {
                    "on a thread pool; one-thread plans need Parallelism::Sequential"
                } else {
                    "on one thread; Exec::Pool needs Parallelism::Threads"
                }
            )));
        }
        if plan.stresses == Stresses::OnDemand && !self.on_demand_allowed() {
            return Err(McaError::Invalid(format!(
                "plan {plan}: the step reads the stresses (plasticity, fracture, finite-strain \
                 faces or sleeping regions), so they cannot be left to be computed on demand"
            )));
        }
        if plan.kernel == Kernel::Lanes && !self.lanes_allowed() {
            return Err(McaError::Invalid(format!(
                "plan {plan}: the lane kernel is 3D only"
            )));
        }
        self.plan_override = Some(plan);
        Ok(())
    }

    /// This step's route through the stages, from the plan and the state.
    pub(super) fn route(&self, all: bool) -> Route {
        let plan = self.plan();
        let par = plan.exec == Exec::Pool;
        let faces = self.faces.is_some();
        let elastic = self.plastic.is_none() && !self.fracture;
        let fused = plan.exec == Exec::Fused;
        let wave = fused && !faces && all && self.ws.block_end.len() == self.automata.x.len();
        let face_scatter = fused && faces && all && !elastic;
        Route {
            par,
            faces,
            elastic,
            on_demand: plan.stresses == Stresses::OnDemand,
            scatter_predictor: !par && !faces,
            lean: par && !faces && all,
            wave,
            face_scatter,
            fuse_finish: fused && all,
            lanes: plan.kernel == Kernel::Lanes,
            zz_now: (wave || face_scatter)
                && !self.settings.surface_correction
                && !self.automata.szz.is_empty(),
            blocks: false,
        }
    }
}
