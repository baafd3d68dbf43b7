//! A scene made ready to run: lattice, derived parameters, switches and seed marks, all in float64.

use crate::error::Result;
use crate::lattice::Lattice;
use crate::params::Derived;
use crate::real::Real;
use crate::scene::Scene;
use crate::state::{Model, State};
use crate::switches::Switches;

// The estimate lives in `crate::memory`; its names stay reachable here, where a scene is set up.
pub use crate::memory::{
    available_memory, memory_available, parse_mem_available, Available, MemoryEstimate,
    MEMORY_LIMIT_VAR, STATE_COPIES,
};

#[derive(Debug, Clone)]
pub struct Setup {
    pub scene: Scene,
    pub lattice: Lattice,
    pub derived: Derived,
    pub switches: Switches,
    /// Whether each element is a seed (weak element).
    pub seeds: Vec<bool>,
}

impl Setup {
    /// Builds the lattice and derives everything; refuses an unstable dt unless `allow_unstable`.
    ///
    /// Before anything is allocated it also refuses a run longer than
    /// [`crate::scene::MAX_TIME_STEPS`] time steps and a scene whose [`MemoryEstimate`]
    /// exceeds the memory available ([`available_memory`]; not checked where unknown).
    pub fn new(scene: Scene, allow_unstable: bool) -> Result<Setup> {
        scene.loading.check_time_steps()?;
        MemoryEstimate::of(&scene).check_against(memory_available())?;
        Self::build(scene, allow_unstable)
    }

    /// [`Setup::new`] without the memory check: for a run's own parts once it is set up (its
    /// error check after the run), whose memory the process already holds, so that MemAvailable
    /// read then would count the run against itself.
    pub fn within_run(scene: Scene, allow_unstable: bool) -> Result<Setup> {
        scene.loading.check_time_steps()?;
        Self::build(scene, allow_unstable)
    }

    fn build(scene: Scene, allow_unstable: bool) -> Result<Setup> {
        let lattice = Lattice::build(scene.lattice.rows, scene.lattice.columns, scene.material.d);
        let derived = Derived::new(&scene, &lattice, allow_unstable)?;
        let switches = Switches::new(&scene, &derived);
        let mut seeds = vec![false; lattice.len()];
        for &[r, c] in &scene.seeds.elements {
            seeds[lattice.index(r, c)] = true;
        }
        Ok(Setup {
            scene,
            lattice,
            derived,
            switches,
            seeds,
        })
    }

    pub fn model<T: Real>(&self) -> Model<T> {
        Model::new(&self.scene, &self.lattice, &self.derived, &self.seeds)
    }

    /// The state a run starts from: the lattice at rest, with the scene's perturbation if it
    /// has one — every element displaced from its site by a uniform random vector of the
    /// square ±amplitude·d, drawn in element order from ChaCha8 seeded with `seed`, so a
    /// replica is the same on every machine and backend.
    pub fn initial_state<T: Real>(&self, model: &Model<T>) -> State<T> {
        let mut st = State::new(model);
        if let Some(p) = self.scene.perturbation {
            use rand::{Rng, SeedableRng};
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(p.seed);
            let a = p.amplitude * self.lattice.d;
            for k in &mut st.kin {
                let dx: f64 = rng.random_range(-a..=a);
                let dy: f64 = rng.random_range(-a..=a);
                k.u = [T::of(dx), T::of(dy)];
            }
        }
        st
    }

    /// Inward displacement of each wall after `compressive_step` compressive steps
    /// (an integer count times the step size, never a running sum: docs/model.md §5).
    pub fn wall_disp(&self, compressive_step: u64) -> [f64; 4] {
        let w = &self.scene.walls;
        let step = [w.step_x, w.step_x, w.step_y, w.step_y];
        std::array::from_fn(|k| {
            if self.scene.wall_moves(k) {
                compressive_step as f64 * step[k]
            } else {
                0.0
            }
        })
    }

    /// Time steps of the whole run, or of its first `compressive_steps`.
    pub fn time_steps(&self, compressive_steps: u64) -> u64 {
        compressive_steps * self.scene.loading.substeps as u64
    }
}
