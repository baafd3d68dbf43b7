//! Adapter and device from the environment (WGPU_BACKEND, WGPU_ADAPTER_NAME) or an explicit name.

use crate::base::error::{Error, Result};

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

/// Every adapter the instance sees, with its limits (for `cbdem info`); each one's
/// `AdapterInfo::backend` is what `--adapter vulkan`, `--adapter gl:…` select by
/// ([`pick_adapter`], [`adapter_label`]).
pub fn adapters() -> Vec<(wgpu::AdapterInfo, wgpu::Limits, wgpu::Features)> {
    pollster::block_on(instance().enumerate_adapters(wgpu::Backends::all()))
        .into_iter()
        .map(|a| (a.get_info(), a.limits(), a.features()))
        .collect()
}

/// The backend a word names ("vulkan", "vk", "gl", "opengl", "gles", "metal", "dx12", "d3d12",
/// "webgpu", "noop"), case-insensitive.
pub fn backend_named(word: &str) -> Option<wgpu::Backend> {
    use wgpu::Backend as B;
    Some(match word.trim().to_lowercase().as_str() {
        "vulkan" | "vk" => B::Vulkan,
        "gl" | "opengl" | "gles" => B::Gl,
        "metal" => B::Metal,
        "dx12" | "d3d12" => B::Dx12,
        "webgpu" | "browserwebgpu" => B::BrowserWebGpu,
        "noop" => B::Noop,
        _ => return None,
    })
}

/// An adapter as `--adapter` can name it: "vulkan:llvmpipe (LLVM 15.0.6, 256 bits)".
pub fn adapter_label(name: &str, backend: wgpu::Backend) -> String {
    format!("{}:{name}", backend.to_str())
}

/// Which of `adapters` (name and backend, in enumeration order) `wanted` selects: the first
/// whose backend and name both fit. Case-insensitive; `backend:name` (e.g. `gl:llvmpipe`)
/// asks for that backend and a name containing `name` (empty: any); a bare word that is a
/// backend name (`gl`, `vulkan`) asks for that backend; anything else is a part of the name.
/// The error lists the adapters with their backends.
pub fn pick_adapter(
    wanted: &str,
    adapters: &[(String, wgpu::Backend)],
) -> std::result::Result<usize, String> {
    let w = wanted.trim().to_lowercase();
    let (backend, name) = match w.split_once(':') {
        Some((b, n)) if backend_named(b).is_some() => (backend_named(b), n.trim().to_string()),
        _ => match backend_named(&w) {
            Some(b) => (Some(b), String::new()),
            None => (None, w.clone()),
        },
    };
    adapters
        .iter()
        .position(|(n, b)| {
            backend.is_none_or(|want| want == *b) && n.to_lowercase().contains(&name)
        })
        .ok_or_else(|| {
            let list: Vec<String> = adapters.iter().map(|(n, b)| adapter_label(n, *b)).collect();
            format!(
                "no adapter matches {wanted:?}{}; adapters: {}; name one by a part of its name, \
                 by its backend (vulkan, gl, metal, dx12) or by both as backend:name (e.g. gl:llvmpipe)",
                match backend {
                    Some(b) if !name.is_empty() => {
                        format!(" (backend {}, name containing {name:?})", b.to_str())
                    }
                    Some(b) => format!(" (backend {})", b.to_str()),
                    None => format!(" (name containing {name:?})"),
                },
                if list.is_empty() {
                    "none".into()
                } else {
                    list.join(", ")
                }
            )
        })
}

impl GpuContext {
    /// Picks the adapter `name` selects ([`pick_adapter`]: a part of its name, its backend, or
    /// `backend:name`), else WGPU_ADAPTER_NAME's, else the default one. Unlike wgpu's helper, a
    /// name that matches nothing is an error listing the adapters, not a panic.
    pub fn new(name: Option<&str>) -> Result<GpuContext> {
        let instance = instance();
        let wanted = name
            .map(str::to_string)
            .or_else(|| std::env::var("WGPU_ADAPTER_NAME").ok());
        let adapter = match wanted {
            Some(w) => {
                let mut all =
                    pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
                let named: Vec<(String, wgpu::Backend)> = all
                    .iter()
                    .map(|a| {
                        let i = a.get_info();
                        (i.name, i.backend)
                    })
                    .collect();
                let k = pick_adapter(&w, &named).map_err(Error::Gpu)?;
                all.swap_remove(k)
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
