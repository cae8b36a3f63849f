//! GPU time per pass from timestamp queries written at the start and end of each pass.
//!
//! Results are read back without stalling: a frame's timestamps are copied to a
//! mappable buffer after its submit and read when the map completes (next frame, or
//! after a `poll`). Frames that find the buffer still mapped record no timestamps.

use std::sync::Arc;
use std::sync::atomic::{AtomicU8, Ordering};

/// Readback state: idle, waiting for the map, or mapped and ready to read.
const IDLE: u8 = 0;
const PENDING: u8 = 1;
const READY: u8 = 2;
/// Bytes between slots in the resolve buffer: `QUERY_RESOLVE_BUFFER_ALIGNMENT`.
const SLOT_STRIDE: u64 = wgpu::QUERY_RESOLVE_BUFFER_ALIGNMENT;

/// Timestamp queries for up to `capacity` passes, and the latest times per pass.
pub struct GpuTimer {
    queries: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    state: Arc<AtomicU8>,
    period_ns: f32,
    capacity: u32,
    /// Which pass slots wrote timestamps in the frame being read back.
    written: Vec<bool>,
    /// Whether the frame being encoded records timestamps (the readback was free).
    recording: bool,
    /// Names of the slots, in order.
    names: Vec<&'static str>,
    /// Latest GPU milliseconds per pass (`None`: the pass did not run that frame).
    latest: Vec<Option<f64>>,
}

impl GpuTimer {
    /// A timer for the passes `names`, or `None` when the device has no timestamp
    /// queries (many CPU rasterizers and GL drivers).
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, names: &[&'static str]) -> Option<Self> {
        if !device.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
            return None;
        }
        let capacity = names.len() as u32;
        let count = capacity * 2;
        let queries = device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("pass timestamps"),
            ty: wgpu::QueryType::Timestamp,
            count,
        });
        // Each slot resolves to its own aligned offset (wgpu requires 256 bytes).
        let bytes = u64::from(capacity) * SLOT_STRIDE;
        let resolve = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("timestamp resolve"),
            size: bytes,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("timestamp readback"),
            size: bytes,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Some(Self {
            queries,
            resolve,
            readback,
            state: Arc::new(AtomicU8::new(IDLE)),
            period_ns: queue.get_timestamp_period(),
            capacity,
            written: vec![false; names.len()],
            recording: false,
            names: names.to_vec(),
            latest: vec![None; names.len()],
        })
    }

    /// Whether this frame can record timestamps (the last readback has been taken).
    pub fn begin_frame(&mut self) -> bool {
        if self.state.load(Ordering::Acquire) == READY {
            self.take_results();
        }
        self.recording = self.state.load(Ordering::Acquire) == IDLE;
        if self.recording {
            self.written.iter_mut().for_each(|w| *w = false);
        }
        self.recording
    }

    /// Timestamp writes for pass `slot`: `begin` on its first render pass, `end` on
    /// its last (one pass that is both gets both).
    pub fn writes(
        &mut self,
        slot: usize,
        begin: bool,
        end: bool,
    ) -> Option<wgpu::RenderPassTimestampWrites<'_>> {
        if slot as u32 >= self.capacity || !(begin || end) {
            return None;
        }
        self.written[slot] = true;
        let base = slot as u32 * 2;
        Some(wgpu::RenderPassTimestampWrites {
            query_set: &self.queries,
            beginning_of_pass_write_index: begin.then_some(base),
            end_of_pass_write_index: end.then_some(base + 1),
        })
    }

    /// Resolves the written slots and copies them for readback (after the last pass).
    pub fn resolve(&self, encoder: &mut wgpu::CommandEncoder) {
        for (slot, _) in self.written.iter().enumerate().filter(|(_, w)| **w) {
            let first = slot as u32 * 2;
            encoder.resolve_query_set(
                &self.queries,
                first..first + 2,
                &self.resolve,
                slot as u64 * SLOT_STRIDE,
            );
        }
        if self.written.iter().any(|w| *w) {
            encoder.copy_buffer_to_buffer(&self.resolve, 0, &self.readback, 0, self.resolve.size());
        }
    }

    /// Starts reading this frame's timestamps back (after its submit).
    pub fn after_submit(&mut self) {
        if !std::mem::take(&mut self.recording) || !self.written.iter().any(|w| *w) {
            return;
        }
        self.state.store(PENDING, Ordering::Release);
        let state = self.state.clone();
        self.readback
            .map_async(wgpu::MapMode::Read, .., move |result| {
                state.store(if result.is_ok() { READY } else { IDLE }, Ordering::Release);
            });
    }

    fn take_results(&mut self) {
        if let Ok(view) = self.readback.get_mapped_range(..) {
            let ticks: &[u64] = bytemuck::cast_slice(&view);
            let stride = (SLOT_STRIDE / 8) as usize;
            for (slot, latest) in self.latest.iter_mut().enumerate() {
                *latest = self.written[slot].then(|| {
                    let (a, b) = (ticks[slot * stride], ticks[slot * stride + 1]);
                    b.saturating_sub(a) as f64 * f64::from(self.period_ns) * 1e-6
                });
            }
        }
        self.readback.unmap();
        self.state.store(IDLE, Ordering::Release);
    }

    /// The latest GPU time per pass, ms, by name (passes that did not run are left out).
    pub fn latest(&mut self) -> Vec<(&'static str, f64)> {
        if self.state.load(Ordering::Acquire) == READY {
            self.take_results();
        }
        self.names
            .iter()
            .zip(&self.latest)
            .filter_map(|(n, t)| t.map(|t| (*n, t)))
            .collect()
    }
}
