//! Which backend runs a scene, and the engine it opens.

pub mod quasi_static;

use std::sync::Arc;

use crate::backend::quasi_static::{GpuQuasiStatic, QuasiStatic};
use crate::base::error::Result;
use crate::base::observe::Observer;
use crate::cpu::engine::CpuEngine;
use crate::engine::Engine;
use crate::fast::FastEngine;
use crate::gpu::layout::GpuPath;
use crate::gpu::{GpuContext, GpuEngine};
use crate::model::setup::Setup;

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
    /// The CPU reference ([`crate::cpu`], [`crate::cpu::step`]): the readable twin of the WGSL kernels.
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
    engine_on(setup, backend, None, observer)
}

/// The device a GPU backend's scenes share: opened once for a sweep, so every scene's engine
/// submits to the same device and queue. `None` for a CPU backend, and for `Auto` where no
/// adapter opens.
pub fn shared_device(backend: &Backend) -> Result<Option<Arc<GpuContext>>> {
    Ok(match backend {
        Backend::Gpu { adapter, .. } => Some(Arc::new(GpuContext::new(adapter.as_deref())?)),
        Backend::Auto { adapter, .. } => GpuContext::new(adapter.as_deref()).ok().map(Arc::new),
        _ => None,
    })
}

/// [`engine`] on an open device where one is given (GPU backends only; the others ignore it).
pub fn engine_on(
    setup: &Setup,
    backend: &Backend,
    device: Option<&Arc<GpuContext>>,
    observer: &dyn Observer,
) -> Result<Box<dyn Engine>> {
    let open_gpu = |adapter: &Option<String>, path: Option<GpuPath>| match device {
        Some(d) => GpuEngine::on(d.clone(), setup, path),
        None => GpuEngine::with_path(setup, adapter.as_deref(), path),
    };
    let quasi = setup.switches.cap_quasi_static;
    // A reading under exploration lives in the CPU reference alone: every other engine refuses
    // it by name (the quasi-static host loop too: its cap ratio knows the ported readings only).
    if let Some(reading) = setup.scene.readings.twin_only() {
        let refuse =
            |backend: &'static str| Err(crate::base::error::Error::TwinOnly { reading, backend });
        match backend {
            Backend::CpuReference { .. } if quasi => return refuse("quasi-static cap check"),
            Backend::CpuReference { .. } => {}
            Backend::Cpu { .. } => return refuse("fast CPU path (--backend cpu)"),
            Backend::Gpu { .. } => return refuse("GPU backend"),
            Backend::Auto { .. } => return refuse("auto backend (GPU or fast CPU path)"),
        }
    }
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
        Backend::Gpu { adapter, path } => gpu(open_gpu(adapter, *path)?),
        Backend::Auto {
            precision,
            threads,
            adapter,
            path,
        } => match open_gpu(adapter, *path) {
            Ok(g) => gpu(g),
            Err(e) => {
                observer.note(&format!("auto backend: {e}; using the CPU"));
                cpu(*precision, *threads, true)
            }
        },
    })
}
