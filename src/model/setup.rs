//! A scene made ready to run: lattice, derived parameters, switches and seed marks, all in float64.

use crate::base::error::Result;
use crate::base::real::Real;
use crate::model::lattice::Lattice;
use crate::model::params::Derived;
use crate::model::records::Row;
use crate::model::servo::{OtherPair, ServoPath};
use crate::model::state::{Model, State};
use crate::model::switches::Switches;
use crate::scene::Scene;

// The estimate lives in `crate::model::memory`; its names stay reachable here, where a scene is set up.
pub use crate::model::memory::{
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
    /// The stress-controlled walls' recorded path, where the scene has a servo.
    pub servo: Option<ServoPath>,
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
        let servo = scene.walls.servo.map(|servo| {
            let touching = lattice.touching_walls();
            let w = &scene.walls;
            let step = if servo.pair().0[0] == 0 {
                w.step_y
            } else {
                w.step_x
            };
            ServoPath::new(servo, touching, derived.kw, lattice.d, step)
        });
        Ok(Setup {
            scene,
            lattice,
            derived,
            switches,
            seeds,
            servo,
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

    /// Inward displacement of each wall during compressive step `compressive_step`: for a
    /// strain-controlled wall an integer count times the step size, never a running sum
    /// (docs/model.md §5); for a wall the servo holds, where its recorded path has put it.
    pub fn wall_disp(&self, compressive_step: u64) -> [f64; 4] {
        let step = self.wall_steps();
        // From the start (`None`) the count alone: 0.0 + a −0.0 would turn it into +0.0.
        let counted = |k: usize, from: Option<f64>, steps: u64| match from {
            _ if !self.scene.wall_moves(k) => from.unwrap_or(0.0),
            None => steps as f64 * step[k],
            Some(f) => f + steps as f64 * step[k],
        };
        let Some(s) = &self.servo else {
            return std::array::from_fn(|k| counted(k, None, compressive_step));
        };
        let (held, other) = s.disp(compressive_step);
        std::array::from_fn(|k| {
            if s.held.walls.contains(&k) {
                held
            } else {
                match other {
                    OtherPair::Held(disp) => disp,
                    OtherPair::Loading { from, steps } => counted(k, Some(from), steps),
                }
            }
        })
    }

    /// Each wall's strain-controlled step (left, right, bottom, top).
    fn wall_steps(&self) -> [f64; 4] {
        let w = &self.scene.walls;
        [w.step_x, w.step_x, w.step_y, w.step_y]
    }

    /// The most wall `k` moves in one compressive step (m).
    pub fn wall_step(&self, k: usize) -> f64 {
        let step = if self.scene.wall_moves(k) {
            self.wall_steps()[k]
        } else {
            0.0
        };
        match &self.servo {
            Some(s) if s.held.walls.contains(&k) => s.held.max_step,
            Some(s) if s.servo.confine_steps > 0 => step.max(s.other.max_step),
            _ => step,
        }
    }

    /// Moves the servo's walls after the compressive step of `row`, just measured (nothing
    /// without a servo). Only the loading driver calls it, once per step in order.
    pub fn record_servo(&self, row: &Row) {
        if let Some(s) = &self.servo {
            let disp = self.wall_disp(row.compressive_step);
            let height = self.lattice.height - disp[2] - disp[3];
            let width = self.lattice.width - disp[0] - disp[1];
            // A side wall is as long as the specimen is high, a top or bottom one as it is wide.
            let lengths = if s.held.walls[0] == 0 {
                [height, width]
            } else {
                [width, height]
            };
            s.record(row, lengths);
        }
    }

    /// The servo's path replayed from a run's `rows` (a resume, a chunk of a notebook's
    /// engine), as the run that measured them recorded it.
    pub fn replay_servo(&self, rows: &[Row]) {
        if let Some(s) = &self.servo {
            s.reset();
            for row in rows {
                self.record_servo(row);
            }
        }
    }

    /// Whether element i's site lies within `diameters` element diameters of a wall the
    /// scene has (strictly).
    pub fn near_wall(&self, i: usize, diameters: f64) -> bool {
        let lat = &self.lattice;
        let [x, y] = lat.pos[i];
        let dist = [x, lat.width - x, y, lat.height - y];
        (0..4).any(|w| self.scene.wall_exists(w) && dist[w] < diameters * lat.d)
    }

    /// Time steps of the whole run, or of its first `compressive_steps`.
    pub fn time_steps(&self, compressive_steps: u64) -> u64 {
        compressive_steps * self.scene.loading.substeps as u64
    }
}
