//! The scene's GPU data, built once a frame before any pass runs (Bevy's prepare
//! step): meshes, materials, instances with their world boxes, the lights in shader
//! order, the view's cluster lists and the shadow maps' plan. The depth prepass, the
//! lit pass and the shadow pass each read it; none of them owns it.

use crate::render::clusters::{ClusterBuffer, ClusterView};
use crate::render::culling::WorldBox;
use crate::render::extract::{CameraView, InstanceRaw, RenderScene};
use crate::render::lights::LightBuffer;
use crate::render::loader::Workers;
use crate::render::materials::MaterialBindings;
use crate::render::meshes::MeshCache;
use crate::render::passes::shadow_layers::CasterSpan;
use crate::render::passes::shadows::CasterDraw;
use crate::render::shadow_maps::ShadowMaps;
use crate::render::util;

/// Every instance as uploaded, and its world box for culling.
pub struct Instances {
    /// The vertex buffer of [`InstanceRaw`]s the passes draw from.
    pub buffer: wgpu::Buffer,
    capacity: usize,
    /// The instances as uploaded (a spot light's map is kept while its casters' stay).
    pub raw: Vec<InstanceRaw>,
    /// Each instance's world box, in the same order.
    pub boxes: Vec<WorldBox>,
    /// Instance data writes so far (tests check static scenes are not re-sent).
    pub uploads: u64,
}

/// The scene's GPU data (see the module docs).
pub struct SceneGpu {
    /// Material uniforms and maps.
    pub materials: MaterialBindings,
    /// Meshes by shape, built on the asset workers.
    pub meshes: MeshCache,
    /// This frame's instances.
    pub instances: Instances,
    /// The lights every pipeline reads, in shader order.
    pub lights: LightBuffer,
    /// Which bounded lights each cluster of the view lists.
    pub clusters: ClusterBuffer,
    /// The camera as this frame's clusters were built for it.
    pub view: ClusterView,
    /// Whether this frame's lights go through the cluster lists.
    pub clustered: bool,
    /// The shadow maps and their plan.
    pub shadow_maps: ShadowMaps,
    /// Bumped whenever a texture or buffer the passes bind was replaced, so they
    /// rebuild their bind groups.
    pub generation: u64,
}

impl SceneGpu {
    /// Empty data for `gpu`; textures decode and meshes build on worker threads.
    pub fn new(gpu: &crate::render::Gpu) -> Self {
        let device = &gpu.device;
        // Anisotropic filtering is nearly free on a GPU but costs a CPU rasterizer
        // 6× the frame time (1089 vs 171 ms at 1280x720 on llvmpipe): trilinear there.
        let anisotropic = gpu
            .adapter
            .get_downlevel_capabilities()
            .flags
            .contains(wgpu::DownlevelFlags::ANISOTROPIC_FILTERING)
            && gpu.adapter.get_info().device_type != wgpu::DeviceType::Cpu;
        let assets = crate::scene::assets_dir();
        let workers = Workers::for_assets();
        Self {
            materials: MaterialBindings::new(
                device,
                &gpu.queue,
                (anisotropic, &assets),
                workers.clone(),
            ),
            meshes: MeshCache::new(workers),
            instances: Instances {
                buffer: util::writable_buffer(device, "instances", 0, wgpu::BufferUsages::VERTEX),
                capacity: 0,
                raw: Vec::new(),
                boxes: Vec::new(),
                uploads: 0,
            },
            lights: LightBuffer::new(device, 16),
            clusters: ClusterBuffer::new(device),
            view: ClusterView::new(&CameraView::default(), 1.0),
            clustered: false,
            shadow_maps: ShadowMaps::new(device),
            generation: 0,
        }
    }

    /// Uploads what changed — lights (and the view's clusters), materials, instances,
    /// finished textures and meshes — asks for meshes the first time a batch needs
    /// them, and plans the shadow maps. Never waits for a load.
    pub fn prepare(
        &mut self,
        (device, queue): (&wgpu::Device, &wgpu::Queue),
        aspect: f32,
        scene: &RenderScene,
    ) {
        self.materials.poll(device, queue);
        self.meshes.poll(device);
        let mut replaced = self
            .lights
            .upload(device, queue, &scene.lights, scene.lights_changed);
        self.view = ClusterView::new(&scene.camera, aspect);
        let view = self.view;
        self.clustered = scene.clustered && !self.lights.order().bounds().is_empty();
        if self.clustered {
            let order = self.lights.order();
            replaced |= self
                .clusters
                .update((device, queue), &view, order, scene.lights_changed);
        } else {
            self.clusters.invalidate();
        }
        if scene.materials_changed {
            self.materials.upload(device, queue, &scene.materials);
        }
        if scene.instances_changed {
            self.upload_instances(device, queue, &scene.instances);
            self.instances.boxes = WorldBox::all(&scene.batches, &scene.instances);
            self.instances.raw.clone_from(&scene.instances);
        }
        for batch in &scene.batches {
            self.meshes.ensure(device, batch.shape, batch.kind);
        }
        let maps = self.shadow_maps.generation;
        self.shadow_maps
            .prepare((device, queue), aspect, scene, self.lights.order());
        if replaced || maps != self.shadow_maps.generation {
            self.generation += 1;
        }
    }

    fn upload_instances(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        instances: &[InstanceRaw],
    ) {
        let own = &mut self.instances;
        if instances.len() > own.capacity {
            own.capacity = instances.len().next_power_of_two();
            own.buffer = util::writable_buffer(
                device,
                "instances",
                own.capacity * std::mem::size_of::<InstanceRaw>(),
                wgpu::BufferUsages::VERTEX,
            );
        }
        if !instances.is_empty() {
            queue.write_buffer(&own.buffer, 0, bytemuck::cast_slice(instances));
            own.uploads += 1;
        }
    }

    /// The batches that cast shadows, as draws of their meshes' positions (meshes still
    /// loading are left out, as the scene pass leaves them out).
    pub fn caster_draws(&self, scene: &RenderScene) -> Vec<CasterDraw> {
        scene
            .batches
            .iter()
            .filter(|b| b.casts_shadow)
            .filter_map(|b| {
                let mesh = self.meshes.get(b.shape)?;
                Some(CasterDraw {
                    positions: mesh.positions.clone(),
                    indices: mesh.indices.clone(),
                    index_count: mesh.index_count,
                    span: CasterSpan {
                        shape: b.shape,
                        triangles: mesh.index_count / 3,
                        instances: b.first_instance..b.first_instance + b.count,
                    },
                })
            })
            .collect()
    }

    /// Waits for the textures and meshes still loading and swaps them in, so the next
    /// encode draws everything the scene asked for (offscreen renders; the window
    /// never calls it).
    pub fn wait_for_assets(&mut self, device: &wgpu::Device, queue: &wgpu::Queue) {
        self.materials.wait_for_assets(device, queue);
        self.meshes.wait_for_assets(device);
    }

    /// Whether textures or meshes are still loading.
    pub fn is_loading(&self) -> bool {
        self.materials.is_loading() || self.meshes.is_loading()
    }
}

/// The vertex buffers a depth-only draw of the scene's meshes reads: positions (slot 0,
/// location 0) and each instance's model matrix (slot 1, locations 4–7), as the shadow
/// and selection passes draw them.
pub const POSITION_AND_MODEL: [wgpu::VertexBufferLayout<'static>; 2] = [
    wgpu::VertexBufferLayout {
        array_stride: 12,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &POSITION_ATTRIBUTES,
    },
    wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<InstanceRaw>() as u64,
        step_mode: wgpu::VertexStepMode::Instance,
        attributes: &MODEL_ATTRIBUTES,
    },
];

const POSITION_ATTRIBUTES: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![0 => Float32x3];

// The model matrix only: a depth draw needs no normal correction.
const MODEL_ATTRIBUTES: [wgpu::VertexAttribute; 4] =
    wgpu::vertex_attr_array![4 => Float32x4, 5 => Float32x4, 6 => Float32x4, 7 => Float32x4];
