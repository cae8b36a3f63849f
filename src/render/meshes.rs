//! GPU copies of the meshes, each vertex stream uploaded only once a material needs it.
//!
//! Meshes are built on worker threads ([`crate::render::loader`]) — a level-7 sphere
//! takes a noticeable fraction of a second — and uploaded when ready; until then the
//! batches that use one are not drawn.

use std::collections::{HashMap, HashSet};

use wgpu::util::DeviceExt;

use super::extract::BatchKind;
use super::loader::{Done, Pending, Workers};
use crate::mesh::MeshData;
use crate::mesh::Shape;

/// A mesh's buffers; colour, UV and tangent streams exist only if some batch used them.
pub struct GpuMesh {
    /// Positions, `Float32x3`.
    pub positions: wgpu::Buffer,
    /// Normals, `Float32x3`.
    pub normals: wgpu::Buffer,
    /// Vertex colours, `Float32x4`, for vertex-coloured materials.
    pub colors: Option<wgpu::Buffer>,
    /// UVs (`Float32x2`) and tangents (`Float32x4`), for textured materials.
    pub uvs_tangents: Option<(wgpu::Buffer, wgpu::Buffer)>,
    /// `u32` indices.
    pub indices: wgpu::Buffer,
    /// Number of indices.
    pub index_count: u32,
    data: MeshData,
}

fn vertex_buffer(device: &wgpu::Device, label: &str, contents: &[u8]) -> wgpu::Buffer {
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents,
        usage: wgpu::BufferUsages::VERTEX,
    })
}

impl GpuMesh {
    fn new(device: &wgpu::Device, data: MeshData) -> Self {
        Self {
            positions: vertex_buffer(device, "positions", bytemuck::cast_slice(&data.positions)),
            normals: vertex_buffer(device, "normals", bytemuck::cast_slice(&data.normals)),
            colors: None,
            uvs_tangents: None,
            indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("indices"),
                contents: bytemuck::cast_slice(&data.indices),
                usage: wgpu::BufferUsages::INDEX,
            }),
            index_count: data.indices.len() as u32,
            data,
        }
    }

    /// Uploads the streams `kind` needs if they are not there yet.
    fn ensure(&mut self, device: &wgpu::Device, kind: BatchKind) {
        match kind {
            BatchKind::Plain => {}
            BatchKind::Colored if self.colors.is_none() => {
                self.colors = self
                    .data
                    .colors
                    .as_ref()
                    .map(|c| vertex_buffer(device, "colors", bytemuck::cast_slice(c)));
            }
            BatchKind::Textured if self.uvs_tangents.is_none() => {
                self.uvs_tangents = Some((
                    vertex_buffer(device, "uvs", bytemuck::cast_slice(&self.data.uvs)),
                    vertex_buffer(
                        device,
                        "tangents",
                        bytemuck::cast_slice(&self.data.tangents),
                    ),
                ));
            }
            _ => {}
        }
    }
}

/// Every mesh the scene has drawn, by shape, and the ones being built.
pub struct MeshCache {
    meshes: HashMap<Shape, GpuMesh>,
    workers: Workers,
    building: Pending<Shape, MeshData>,
    /// The streams batches asked for while their mesh was being built.
    wanted: HashMap<Shape, HashSet<BatchKind>>,
    /// Shapes whose build failed: never asked for again, never drawn.
    failed: HashSet<Shape>,
}

impl MeshCache {
    /// An empty cache that builds meshes on `workers`.
    pub fn new(workers: Workers) -> Self {
        Self {
            meshes: HashMap::new(),
            workers,
            building: Pending::default(),
            wanted: HashMap::new(),
            failed: HashSet::new(),
        }
    }

    /// Makes sure `shape` has the streams `kind` needs, or is being built: never waits.
    pub fn ensure(&mut self, device: &wgpu::Device, shape: Shape, kind: BatchKind) {
        if let Some(mesh) = self.meshes.get_mut(&shape) {
            mesh.ensure(device, kind);
        } else if !self.failed.contains(&shape) {
            self.wanted.entry(shape).or_default().insert(kind);
            let what = format!("the {shape:?} mesh");
            self.building
                .submit(&self.workers, shape, what, move || shape.build());
        }
    }

    /// Uploads the meshes that have finished building; returns at once when none has.
    pub fn poll(&mut self, device: &wgpu::Device) {
        let done = self.building.ready();
        self.upload(device, done);
    }

    /// Waits for every mesh still being built and uploads them (offscreen renders).
    pub fn wait_for_assets(&mut self, device: &wgpu::Device) {
        let done = self.building.wait_all();
        self.upload(device, done);
    }

    /// Whether meshes are still being built.
    pub fn is_loading(&self) -> bool {
        !self.building.is_empty()
    }

    fn upload(&mut self, device: &wgpu::Device, done: Vec<Done<Shape, MeshData>>) {
        for (shape, result) in done {
            let kinds = self.wanted.remove(&shape).unwrap_or_default();
            match result {
                Ok(data) => {
                    let mut mesh = GpuMesh::new(device, data);
                    for kind in kinds {
                        mesh.ensure(device, kind);
                    }
                    self.meshes.insert(shape, mesh);
                }
                Err(why) => {
                    log::error!("{why}; it is not drawn");
                    self.failed.insert(shape);
                }
            }
        }
    }

    /// The uploaded mesh for `shape`.
    pub fn get(&self, shape: Shape) -> Option<&GpuMesh> {
        self.meshes.get(&shape)
    }
}
