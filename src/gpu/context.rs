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
    wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env())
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
