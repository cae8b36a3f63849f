//! GPU copies of the meshes, each vertex stream uploaded only once a material needs it.

use std::collections::HashMap;

use wgpu::util::DeviceExt;

use super::extract::BatchKind;
use crate::game::Shape;
use crate::mesh::MeshData;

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

/// Every mesh the scene has drawn, by shape.
#[derive(Default)]
pub struct MeshCache {
    meshes: HashMap<Shape, GpuMesh>,
}

impl MeshCache {
    /// Makes sure `shape` is on the GPU with the streams `kind` needs.
    pub fn ensure(&mut self, device: &wgpu::Device, shape: Shape, kind: BatchKind) {
        self.meshes
            .entry(shape)
            .or_insert_with(|| GpuMesh::new(device, shape.build()))
            .ensure(device, kind);
    }

    /// The uploaded mesh for `shape`.
    pub fn get(&self, shape: Shape) -> Option<&GpuMesh> {
        self.meshes.get(&shape)
    }
}
