//! Which backend runs a scene, and the engine it opens.

use crate::engine::{CpuEngine, Engine};
use crate::error::Result;
use crate::fast::FastEngine;
use crate::gpu::layout::GpuPath;
use crate::gpu::GpuEngine;
use crate::observe::Observer;
use crate::quasi_static::{GpuQuasiStatic, QuasiStatic};
use crate::setup::Setup;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Precision {
    F64,
    F32,
}

/// Which backend runs a scene.
#[derive(Debug, Clone)]
pub enum Backend {
    /// The fast CPU path ([`crate::fast`]), bit for bit the reference; the reference itself under
    /// the quasi-static cap reading.
    Cpu {
        precision: Precision,
        threads: usize,
    },
    /// The CPU reference ([`crate::cpu`], [`crate::step`]): the readable twin of the WGSL kernels.
    CpuReference {
        precision: Precision,
        threads: usize,
    },
    Gpu {
        adapter: Option<String>,
        path: Option<GpuPath>,
    },
    /// The GPU when an adapter is found, else the CPU.
    Auto {
        precision: Precision,
        threads: usize,
        adapter: Option<String>,
        path: Option<GpuPath>,
    },
}

/// The engine of `backend` for the scene; `Auto` tells `observer` when it falls back to the CPU.
pub fn engine(
    setup: &Setup,
    backend: &Backend,
    observer: &dyn Observer,
) -> Result<Box<dyn Engine>> {
    let quasi = setup.switches.cap_quasi_static;
    let cpu = |precision: Precision, threads: usize, fast: bool| -> Box<dyn Engine> {
        match (precision, quasi, fast) {
            (Precision::F64, false, true) => Box::new(FastEngine::<f64>::new(setup, threads)),
            (Precision::F32, false, true) => Box::new(FastEngine::<f32>::new(setup, threads)),
            (Precision::F64, false, false) => Box::new(CpuEngine::<f64>::new(setup, threads)),
            (Precision::F32, false, false) => Box::new(CpuEngine::<f32>::new(setup, threads)),
            (Precision::F64, true, _) => Box::new(QuasiStatic::<f64>::new(setup, threads)),
            (Precision::F32, true, _) => Box::new(QuasiStatic::<f32>::new(setup, threads)),
        }
    };
    let gpu = |g: GpuEngine| -> Box<dyn Engine> {
        if quasi {
            Box::new(GpuQuasiStatic::new(g, setup))
        } else {
            Box::new(g)
        }
    };
    Ok(match backend {
        Backend::Cpu { precision, threads } => cpu(*precision, *threads, true),
        Backend::CpuReference { precision, threads } => cpu(*precision, *threads, false),
        Backend::Gpu { adapter, path } => {
            gpu(GpuEngine::with_path(setup, adapter.as_deref(), *path)?)
        }
        Backend::Auto {
            precision,
            threads,
            adapter,
            path,
        } => match GpuEngine::with_path(setup, adapter.as_deref(), *path) {
            Ok(g) => gpu(g),
            Err(e) => {
                observer.note(&format!("auto backend: {e}; using the CPU"));
                cpu(*precision, *threads, true)
            }
        },
    })
}
