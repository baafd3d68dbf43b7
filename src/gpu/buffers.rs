//! Buffers made and read back: what the state arrays are created with, and the copies of a
//! buffer's bytes to the host (each waits for the queue). Below every other GPU module that
//! holds buffers, so that they need not use one another for it.

use wgpu::util::DeviceExt;

use crate::base::device::GpuContext;
use crate::base::error::{Error, Result};

/// How the state arrays the kernels write are created: bound as storage, read back, written.
pub const STATE_USAGE: wgpu::BufferUsages = wgpu::BufferUsages::STORAGE
    .union(wgpu::BufferUsages::COPY_SRC)
    .union(wgpu::BufferUsages::COPY_DST);

/// A buffer holding `contents`; 16 zero bytes for none (an empty array still needs a buffer to bind).
pub fn buffer_with(
    device: &wgpu::Device,
    label: &str,
    contents: &[u8],
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: if contents.is_empty() {
            &[0; 16]
        } else {
            contents
        },
        usage,
    })
}

/// A buffer of `size` bytes, at least 16, its contents left to the first write.
pub fn buffer_of(
    device: &wgpu::Device,
    label: &str,
    size: u64,
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.max(16),
        usage,
        mapped_at_creation: false,
    })
}

/// Copies the first `bytes` bytes of `src` to the host (waits for the queue).
pub fn read_bytes(gpu: &GpuContext, src: &wgpu::Buffer, bytes: u64) -> Result<Vec<u8>> {
    read_bytes_at(gpu, src, 0, bytes)
}

/// Copies bytes `offset..offset + bytes` of `src` to the host (waits for the queue); both
/// multiples of 4.
pub fn read_bytes_at(
    gpu: &GpuContext,
    src: &wgpu::Buffer,
    offset: u64,
    bytes: u64,
) -> Result<Vec<u8>> {
    let device = &gpu.device;
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: bytes.max(4),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut enc = device.create_command_encoder(&Default::default());
    enc.copy_buffer_to_buffer(src, offset, &staging, 0, bytes);
    gpu.queue.submit([enc.finish()]);
    let slice = staging.slice(..);
    slice.map_async(wgpu::MapMode::Read, |_| {});
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| Error::Gpu(format!("waiting for the device: {e}")))?;
    let data = slice
        .get_mapped_range()
        .map_err(|e| Error::Gpu(format!("mapping a readback buffer: {e:?}")))?
        .to_vec();
    Ok(data)
}

/// The first `count` items of `src`.
pub fn read_vec<P: bytemuck::Pod>(
    gpu: &GpuContext,
    src: &wgpu::Buffer,
    count: usize,
) -> Result<Vec<P>> {
    let bytes = read_bytes(gpu, src, (count * std::mem::size_of::<P>()) as u64)?;
    Ok(bytemuck::pod_collect_to_vec(
        &bytes[..count * std::mem::size_of::<P>()],
    ))
}

/// Items `first..first + count` of `src`.
pub fn read_range<P: bytemuck::Pod>(
    gpu: &GpuContext,
    src: &wgpu::Buffer,
    first: usize,
    count: usize,
) -> Result<Vec<P>> {
    let size = std::mem::size_of::<P>();
    let bytes = read_bytes_at(gpu, src, (first * size) as u64, (count * size) as u64)?;
    Ok(bytemuck::pod_collect_to_vec(&bytes[..count * size]))
}
