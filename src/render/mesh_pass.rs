//! The forward pass: lit, instanced meshes into the HDR target.

use std::collections::HashMap;

use bytemuck::{Pod, Zeroable};
use glam::Mat4;

use super::extract::{InstanceRaw, RenderScene};
use super::lights::LightBuffer;
use super::targets::{DEPTH_FORMAT, HDR_FORMAT};
use crate::game::{MaterialDesc, Shape};

/// Material data as the shader reads it (uniform, padded to 256 bytes per entry).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuMaterial {
    /// Linear RGBA albedo.
    pub base_color: [f32; 4],
    /// rgb specular, a shininess.
    pub specular_shininess: [f32; 4],
    /// rgb emissive, a 1 if vertex colours are used.
    pub emissive_flags: [f32; 4],
    /// Pads the entry to the 256-byte dynamic-offset alignment.
    pub _pad: [[f32; 4]; 13],
}

impl GpuMaterial {
    /// Packs a material.
    pub fn new(m: &MaterialDesc) -> Self {
        Self {
            base_color: m.base_color.to_array(),
            specular_shininess: m.specular.extend(m.shininess).to_array(),
            emissive_flags: m.emissive.extend(m.vertex_colors as u32 as f32).to_array(),
            _pad: [[0.0; 4]; 13],
        }
    }
}

/// Per-frame uniform: camera and light count.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct FrameUniform {
    view_proj: [[f32; 4]; 4],
    camera_pos: [f32; 4],
    counts: [u32; 4],
}

/// A mesh's GPU buffers; only the attribute streams some material uses are uploaded.
struct GpuMesh {
    positions: wgpu::Buffer,
    normals: wgpu::Buffer,
    colors: Option<wgpu::Buffer>,
    indices: wgpu::Buffer,
    index_count: u32,
}

/// Counts of what a frame drew.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DrawStats {
    /// Draw calls issued.
    pub draw_calls: u32,
    /// Triangles submitted (instances × triangles per mesh).
    pub triangles: u64,
}

/// Pipelines and buffers of the forward pass.
pub struct MeshPass {
    plain: wgpu::RenderPipeline,
    colored: wgpu::RenderPipeline,
    frame_layout: wgpu::BindGroupLayout,
    frame_buffer: wgpu::Buffer,
    frame_group: wgpu::BindGroup,
    material_layout: wgpu::BindGroupLayout,
    material_buffer: wgpu::Buffer,
    material_group: wgpu::BindGroup,
    material_capacity: usize,
    instance_buffer: wgpu::Buffer,
    instance_capacity: usize,
    meshes: HashMap<Shape, GpuMesh>,
    /// Instance data writes so far (tests check static scenes are not re-sent).
    pub instance_uploads: u64,
}

fn uniform_entry(
    binding: u32,
    dynamic: bool,
    visibility: wgpu::ShaderStages,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: dynamic,
            min_binding_size: None,
        },
        count: None,
    }
}

fn buffer(
    device: &wgpu::Device,
    label: &str,
    size: usize,
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.max(16) as u64,
        usage: usage | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

const POSITION_ATTRIBUTE: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![0 => Float32x3];
const NORMAL_ATTRIBUTE: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![1 => Float32x3];
const COLOR_ATTRIBUTE: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![2 => Float32x4];
const INSTANCE_ATTRIBUTES: [wgpu::VertexAttribute; 5] = wgpu::vertex_attr_array![
    4 => Float32x4, 5 => Float32x4, 6 => Float32x4, 7 => Float32x4, 8 => Float32x4
];

impl MeshPass {
    /// Builds both pipelines (plain and vertex-coloured) and empty buffers.
    pub fn new(device: &wgpu::Device, lights: &LightBuffer) -> Self {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("mesh.wgsl"),
            source: wgpu::ShaderSource::Wgsl(include_str!("../../shaders/mesh.wgsl").into()),
        });
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("frame layout"),
            entries: &[
                uniform_entry(0, false, wgpu::ShaderStages::VERTEX_FRAGMENT),
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Storage { read_only: true },
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
            ],
        });
        let material_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("material layout"),
            entries: &[uniform_entry(0, true, wgpu::ShaderStages::FRAGMENT)],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("mesh pipeline layout"),
            bind_group_layouts: &[Some(&frame_layout), Some(&material_layout)],
            immediate_size: 0,
        });
        let plain = Self::pipeline(device, &layout, &shader, false);
        let colored = Self::pipeline(device, &layout, &shader, true);
        let frame_buffer = buffer(
            device,
            "frame uniform",
            std::mem::size_of::<FrameUniform>(),
            wgpu::BufferUsages::UNIFORM,
        );
        let frame_group = Self::frame_group(device, &frame_layout, &frame_buffer, lights);
        let material_buffer = buffer(device, "materials", 256, wgpu::BufferUsages::UNIFORM);
        let material_group = Self::material_group(device, &material_layout, &material_buffer);
        Self {
            plain,
            colored,
            frame_layout,
            frame_buffer,
            frame_group,
            material_layout,
            material_buffer,
            material_group,
            material_capacity: 1,
            instance_buffer: buffer(device, "instances", 0, wgpu::BufferUsages::VERTEX),
            instance_capacity: 0,
            meshes: HashMap::new(),
            instance_uploads: 0,
        }
    }

    fn pipeline(
        device: &wgpu::Device,
        layout: &wgpu::PipelineLayout,
        shader: &wgpu::ShaderModule,
        colored: bool,
    ) -> wgpu::RenderPipeline {
        let stream = |stride, attributes| wgpu::VertexBufferLayout {
            array_stride: stride,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes,
        };
        let (position, normal, color) = (
            stream(12, &POSITION_ATTRIBUTE[..]),
            stream(12, &NORMAL_ATTRIBUTE[..]),
            stream(16, &COLOR_ATTRIBUTE[..]),
        );
        let instance = wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<InstanceRaw>() as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &INSTANCE_ATTRIBUTES,
        };
        let buffers: Vec<Option<wgpu::VertexBufferLayout>> = if colored {
            vec![Some(position), Some(normal), Some(color), Some(instance)]
        } else {
            vec![Some(position), Some(normal), Some(instance)]
        };
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(if colored {
                "mesh colored"
            } else {
                "mesh plain"
            }),
            layout: Some(layout),
            vertex: wgpu::VertexState {
                module: shader,
                entry_point: Some(if colored { "vs_colored" } else { "vs_main" }),
                compilation_options: Default::default(),
                buffers: &buffers,
            },
            primitive: wgpu::PrimitiveState {
                cull_mode: Some(wgpu::Face::Back),
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(true),
                // Reversed-Z: nearer is larger.
                depth_compare: Some(wgpu::CompareFunction::Greater),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: shader,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(HDR_FORMAT.into())],
            }),
            multiview_mask: None,
            cache: None,
        })
    }

    fn frame_group(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        frame: &wgpu::Buffer,
        lights: &LightBuffer,
    ) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("frame group"),
            layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: frame.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: lights.buffer().as_entire_binding(),
                },
            ],
        })
    }

    fn material_group(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        materials: &wgpu::Buffer,
    ) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("material group"),
            layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: materials,
                    offset: 0,
                    size: wgpu::BufferSize::new(48),
                }),
            }],
        })
    }

    /// Uploads what changed: camera always, lights/materials/instances on change,
    /// meshes the first time a batch needs them.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &RenderScene,
        lights: &mut LightBuffer,
        view_proj: Mat4,
    ) {
        if lights.upload(device, queue, &scene.lights, scene.lights_changed) {
            self.frame_group =
                Self::frame_group(device, &self.frame_layout, &self.frame_buffer, lights);
        }
        let uniform = FrameUniform {
            view_proj: view_proj.to_cols_array_2d(),
            camera_pos: scene.camera.position.extend(1.0).to_array(),
            counts: [lights.count(), 0, 0, 0],
        };
        queue.write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&uniform));
        if scene.materials_changed {
            self.upload_materials(device, queue, scene);
        }
        if scene.instances_changed {
            self.upload_instances(device, queue, &scene.instances);
        }
        for batch in &scene.batches {
            let mesh = self
                .meshes
                .entry(batch.shape)
                .or_insert_with(|| upload_mesh(device, batch.shape, false));
            if batch.vertex_colors && mesh.colors.is_none() {
                mesh.colors = upload_colors(device, batch.shape);
            }
        }
    }

    fn upload_materials(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &RenderScene,
    ) {
        let data: Vec<GpuMaterial> = scene.materials.iter().map(GpuMaterial::new).collect();
        if data.len() > self.material_capacity {
            self.material_capacity = data.len().next_power_of_two();
            self.material_buffer = buffer(
                device,
                "materials",
                self.material_capacity * std::mem::size_of::<GpuMaterial>(),
                wgpu::BufferUsages::UNIFORM,
            );
            self.material_group =
                Self::material_group(device, &self.material_layout, &self.material_buffer);
        }
        if !data.is_empty() {
            queue.write_buffer(&self.material_buffer, 0, bytemuck::cast_slice(&data));
        }
    }

    fn upload_instances(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        instances: &[InstanceRaw],
    ) {
        if instances.len() > self.instance_capacity {
            self.instance_capacity = instances.len().next_power_of_two();
            self.instance_buffer = buffer(
                device,
                "instances",
                self.instance_capacity * std::mem::size_of::<InstanceRaw>(),
                wgpu::BufferUsages::VERTEX,
            );
        }
        if !instances.is_empty() {
            queue.write_buffer(&self.instance_buffer, 0, bytemuck::cast_slice(instances));
            self.instance_uploads += 1;
        }
    }

    /// Records one instanced draw per batch.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>, scene: &RenderScene) -> DrawStats {
        let mut stats = DrawStats::default();
        pass.set_bind_group(0, &self.frame_group, &[]);
        for batch in &scene.batches {
            let Some(mesh) = self.meshes.get(&batch.shape) else {
                continue;
            };
            let offset = batch.material.0 * std::mem::size_of::<GpuMaterial>() as u32;
            if batch.material.0 as usize >= scene.materials.len() {
                continue;
            }
            pass.set_bind_group(1, &self.material_group, &[offset]);
            pass.set_vertex_buffer(0, mesh.positions.slice(..));
            pass.set_vertex_buffer(1, mesh.normals.slice(..));
            let instance_slot = match (&mesh.colors, batch.vertex_colors) {
                (Some(colors), true) => {
                    pass.set_pipeline(&self.colored);
                    pass.set_vertex_buffer(2, colors.slice(..));
                    3
                }
                _ => {
                    pass.set_pipeline(&self.plain);
                    2
                }
            };
            pass.set_vertex_buffer(instance_slot, self.instance_buffer.slice(..));
            pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            let instances = batch.first_instance..batch.first_instance + batch.count;
            pass.draw_indexed(0..mesh.index_count, 0, instances);
            stats.draw_calls += 1;
            stats.triangles += (mesh.index_count / 3) as u64 * batch.count as u64;
        }
        stats
    }
}

fn upload_mesh(device: &wgpu::Device, shape: Shape, with_colors: bool) -> GpuMesh {
    use wgpu::util::DeviceExt;
    let data = shape.build();
    let init = |label, contents: &[u8], usage| {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents,
            usage,
        })
    };
    GpuMesh {
        positions: init(
            "positions",
            bytemuck::cast_slice(&data.positions),
            wgpu::BufferUsages::VERTEX,
        ),
        normals: init(
            "normals",
            bytemuck::cast_slice(&data.normals),
            wgpu::BufferUsages::VERTEX,
        ),
        colors: if with_colors {
            upload_colors(device, shape)
        } else {
            None
        },
        indices: init(
            "indices",
            bytemuck::cast_slice(&data.indices),
            wgpu::BufferUsages::INDEX,
        ),
        index_count: data.indices.len() as u32,
    }
}

fn upload_colors(device: &wgpu::Device, shape: Shape) -> Option<wgpu::Buffer> {
    use wgpu::util::DeviceExt;
    let colors = shape.build().colors?;
    Some(
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("colors"),
            contents: bytemuck::cast_slice(&colors),
            usage: wgpu::BufferUsages::VERTEX,
        }),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn material_entries_fill_the_dynamic_offset_alignment() {
        assert_eq!(std::mem::size_of::<GpuMaterial>(), 256);
        let m = GpuMaterial::new(&MaterialDesc::flat("x", glam::Vec3::ONE).with_vertex_colors());
        assert_eq!(m.emissive_flags[3], 1.0, "vertex-colour flag packed");
    }
}
