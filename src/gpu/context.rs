//! Adapter and device from the environment (WGPU_BACKEND, WGPU_ADAPTER_NAME) or an explicit name.

use crate::error::{Error, Result};

/// A device and queue with the adapter's own limits.
pub struct GpuContext {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
    pub limits: wgpu::Limits,
}

fn instance() -> wgpu::Instance {
    quiet_mesa();
    wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env())
}

/// Mesa prints "error: XDG_RUNTIME_DIR is invalid" at every instance creation when the variable
/// is unset (CI, containers, ssh without a session), so a run that succeeds shows "error"
/// twice. Where it is unset, point it at a private folder first, once per process.
fn quiet_mesa() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        if std::env::var_os("XDG_RUNTIME_DIR").is_some() {
            return;
        }
        // One per user, reused: nothing is left behind per run.
        // SAFETY: getuid has no preconditions.
        let uid = unsafe { libc::getuid() };
        let dir = std::env::temp_dir().join(format!("cbdem-runtime-{uid}"));
        if std::fs::create_dir_all(&dir).is_ok() {
            #[cfg(unix)]
            {
                use std::os::unix::fs::PermissionsExt;
                let _ = std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700));
            }
            // The first GPU call of the process, before any thread of ours reads the environment.
            std::env::set_var("XDG_RUNTIME_DIR", &dir);
        }
    });
}

/// Every adapter the instance sees, with its limits (for `cbdem info`).
pub fn adapters() -> Vec<(wgpu::AdapterInfo, wgpu::Limits, wgpu::Features)> {
    pollster::block_on(instance().enumerate_adapters(wgpu::Backends::all()))
        .into_iter()
        .map(|a| (a.get_info(), a.limits(), a.features()))
        .collect()
}

impl GpuContext {
    /// Picks the adapter whose name contains `name` (case-insensitive), else
    /// WGPU_ADAPTER_NAME's, else the default one. Unlike wgpu's helper, a name
    /// that matches nothing is an error listing the adapters, not a panic.
    pub fn new(name: Option<&str>) -> Result<GpuContext> {
        let instance = instance();
        let wanted = name
            .map(str::to_string)
            .or_else(|| std::env::var("WGPU_ADAPTER_NAME").ok())
            .map(|s| s.to_lowercase());
        let adapter = match wanted {
            Some(w) => {
                let all = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
                let names: Vec<String> = all.iter().map(|a| a.get_info().name).collect();
                all.into_iter()
                    .find(|a| a.get_info().name.to_lowercase().contains(&w))
                    .ok_or_else(|| Error::Gpu(format!("no adapter name contains {w:?}; adapters: {names:?}")))?
            }
            None => pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))
                .map_err(|e| Error::Gpu(format!("no GPU adapter found ({e}); is a Vulkan driver such as mesa-vulkan-drivers installed?")))?,
        };
        let info = adapter.get_info();
        let limits = adapter.limits();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("cbdem"),
            required_limits: limits.clone(),
            ..Default::default()
        }))
        .map_err(|e| Error::Gpu(format!("cannot open a device on {}: {e}", info.name)))?;
        Ok(GpuContext {
            device,
            queue,
            info,
            limits,
        })
    }

    /// "llvmpipe (LLVM 15.0.6, 256 bits), Vulkan".
    pub fn describe(&self) -> String {
        format!("{} ({:?})", self.info.name, self.info.backend)
    }
}
