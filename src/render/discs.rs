//! Headless wgpu render pass: instanced discs into an offscreen RGBA texture, read back without
//! row padding (the CPU draws the same discs where no adapter opens: [`super::cpu_discs`]).

use std::sync::Arc;

use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

use crate::base::error::{Error, Result};
use crate::gpu::GpuContext;

/// The disc rim of `shaders/render.wgsl`, for what draws or quantises the same discs on the
/// CPU: its width (px, of the radius) and its shade (the share of the disc's colour).
pub const RIM_PX: f32 = 1.2;
pub const RIM_SHADE: f32 = 0.45;

/// One disc (WGSL vertex inputs of `vs_disc`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct Disc {
    /// Centre in pixels from the top left.
    pub center: [f32; 2],
    /// Radius in pixels.
    pub radius: f32,
    /// Linear RGBA in 0..1.
    pub color: [f32; 4],
}

/// Draws discs into an offscreen frame on a device of its own or one shared with the engine.
pub struct DiscRenderer {
    gpu: Arc<GpuContext>,
    pipeline: wgpu::RenderPipeline,
    bind_group: wgpu::BindGroup,
    texture: wgpu::Texture,
    readback: wgpu::Buffer,
    width: u32,
    height: u32,
    padded_row: u32,
}

impl DiscRenderer {
    /// Whether the adapter is a software one (lavapipe, llvmpipe): `auto` draws on the CPU then.
    pub fn is_software(&self) -> bool {
        self.gpu.info.device_type == wgpu::DeviceType::Cpu
    }

    /// Opens the default adapter (WGPU_ADAPTER_NAME's, if set) for frames of `width`×`height`.
    pub fn new(width: u32, height: u32) -> Result<DiscRenderer> {
        Self::open(None, width, height)
    }

    /// Opens the adapter `adapter` names ([`GpuContext::new`]), for runs without a GPU engine.
    pub fn open(adapter: Option<&str>, width: u32, height: u32) -> Result<DiscRenderer> {
        let gpu = GpuContext::new(adapter).map_err(|e| match e {
            Error::Gpu(why) => Error::Gpu(format!(
                "frames drawn with wgpu need an adapter (lavapipe will do; --renderer cpu needs none): {why}"
            )),
            other => other,
        })?;
        Self::on(Arc::new(gpu), width, height)
    }

    /// Renders on an open device, the GPU engine's say, so a run opens one device only.
    pub fn on(gpu: Arc<GpuContext>, width: u32, height: u32) -> Result<DiscRenderer> {
        let device = &gpu.device;
        // wgpu panics (a validation error) on a texture past the adapter's limit: a tall or wide
        // lattice (200 × 16 elements) or a large --width reaches lavapipe's 16384 px. Refused
        // here, `auto` draws such frames on the CPU instead.
        let limits = device.limits();
        let max = limits.max_texture_dimension_2d;
        let readback = (width as u64 * 4).div_ceil(256) * 256 * height as u64;
        if width == 0 || height == 0 || width > max || height > max {
            return Err(Error::Picture(format!(
                "a frame of {width}×{height} px does not fit this adapter's textures (at most {max}×{max} px): draw it with --renderer cpu, or ask for a smaller --width"
            )));
        }
        if readback > limits.max_buffer_size {
            return Err(Error::Picture(format!(
                "a frame of {width}×{height} px needs a {readback}-byte read-back buffer, over this adapter's {} bytes: draw it with --renderer cpu, or ask for a smaller --width",
                limits.max_buffer_size
            )));
        }
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("render"),
            source: wgpu::ShaderSource::Wgsl(include_str!("../../shaders/render.wgsl").into()),
        });
        let view = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("view"),
            contents: bytemuck::cast_slice(&[width as f32, height as f32, 0.0, 0.0]),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("view"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("view"),
            layout: &bgl,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: view.as_entire_binding(),
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("render"),
            bind_group_layouts: &[Some(&bgl)],
            immediate_size: 0,
        });
        let attributes = wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32, 2 => Float32x4];
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("discs"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_disc"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<Disc>() as u64,
                    step_mode: wgpu::VertexStepMode::Instance,
                    attributes: &attributes,
                })],
            },
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_disc"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: wgpu::TextureFormat::Rgba8Unorm,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            primitive: Default::default(),
            depth_stencil: None,
            multisample: Default::default(),
            multiview_mask: None,
            cache: None,
        });
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("frame"),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8Unorm,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        // Rows of a texture copy are padded to 256 bytes.
        let padded_row = (width * 4).div_ceil(256) * 256;
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame readback"),
            size: padded_row as u64 * height as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Ok(DiscRenderer {
            gpu,
            pipeline,
            bind_group,
            texture,
            readback,
            width,
            height,
            padded_row,
        })
    }

    /// Renders `discs` on a white background; returns tightly packed RGBA rows.
    pub fn render(&self, discs: &[Disc]) -> Result<Vec<u8>> {
        let device = &self.gpu.device;
        let instances = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("discs"),
            contents: if discs.is_empty() {
                &[0; 28]
            } else {
                bytemuck::cast_slice(discs)
            },
            usage: wgpu::BufferUsages::VERTEX,
        });
        let view = self.texture.create_view(&Default::default());
        let mut enc = device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("frame"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::WHITE),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &self.bind_group, &[]);
            pass.set_vertex_buffer(0, instances.slice(..));
            pass.draw(0..6, 0..discs.len() as u32);
        }
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(self.height),
                },
            },
            wgpu::Extent3d {
                width: self.width,
                height: self.height,
                depth_or_array_layers: 1,
            },
        );
        self.gpu.queue.submit([enc.finish()]);
        let slice = self.readback.slice(..);
        slice.map_async(wgpu::MapMode::Read, |_| {});
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| Error::Gpu(format!("waiting for a frame: {e}")))?;
        let mut rgba = Vec::with_capacity((self.width * self.height * 4) as usize);
        {
            let data = slice
                .get_mapped_range()
                .map_err(|e| Error::Gpu(format!("mapping a frame: {e:?}")))?;
            for row in data.chunks(self.padded_row as usize) {
                rgba.extend_from_slice(&row[..(self.width * 4) as usize]);
            }
        }
        self.readback.unmap();
        Ok(rgba)
    }
}
