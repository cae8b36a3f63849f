//! Recording the forward pass's draws: the depth prepass and the lit batches.

use super::{DrawStats, MeshPass};
use crate::render::extract::BatchKind;
use crate::render::passes::PassInputs;

impl MeshPass {
    /// Records the prepass: every batch's depth, one pipeline for all.
    pub(super) fn draw_depth(&self, pass: &mut wgpu::RenderPass<'_>, inputs: &PassInputs<'_>) {
        let (scene, data) = (inputs.scene, inputs.data);
        pass.set_pipeline(&self.pipelines.depth);
        pass.set_bind_group(0, &self.frame_group, &[]);
        pass.set_vertex_buffer(1, data.instances.buffer.slice(..));
        for (index, batch) in scene.batches.iter().enumerate() {
            // Exactly the batches and runs `draw` shades: depth without colour would be
            // a hole.
            let Some(mesh) = data.meshes.get(batch.shape) else {
                continue;
            };
            let runs = self.runs_of(index);
            if !data.materials.has(batch.material) || runs.is_empty() {
                continue;
            }
            pass.set_vertex_buffer(0, mesh.positions.slice(..));
            pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            for run in runs {
                pass.draw_indexed(0..mesh.index_count, 0, run.clone());
            }
        }
    }

    /// Records one instanced draw per run of visible instances of each batch.
    pub(super) fn draw(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        inputs: &PassInputs<'_>,
    ) -> DrawStats {
        let (scene, data) = (inputs.scene, inputs.data);
        let mut stats = DrawStats::default();
        pass.set_bind_group(0, &self.frame_group, &[]);
        for (index, batch) in scene.batches.iter().enumerate() {
            let Some(mesh) = data.meshes.get(batch.shape) else {
                continue;
            };
            let runs = self.runs_of(index);
            let seen: u32 = runs.iter().map(|r| r.len() as u32).sum();
            let triangles = u64::from(mesh.index_count / 3);
            let culled = u64::from(batch.count - seen);
            stats.scene.instances_culled += culled;
            stats.scene.triangles_culled += culled * triangles;
            if runs.is_empty() || !data.materials.bind(pass, batch.material) {
                continue;
            }
            pass.set_vertex_buffer(0, mesh.positions.slice(..));
            pass.set_vertex_buffer(1, mesh.normals.slice(..));
            // A material may ask for a stream the mesh lacks (vertex colours on a cube):
            // it is then drawn plain rather than not at all.
            let instance_slot = match (batch.kind, &mesh.colors, &mesh.uvs_tangents) {
                (BatchKind::Colored, Some(colors), _) => {
                    pass.set_pipeline(&self.pipelines.colored);
                    pass.set_vertex_buffer(2, colors.slice(..));
                    3
                }
                (BatchKind::Textured, _, Some((uvs, tangents))) => {
                    pass.set_pipeline(&self.pipelines.textured);
                    pass.set_vertex_buffer(2, uvs.slice(..));
                    pass.set_vertex_buffer(3, tangents.slice(..));
                    4
                }
                _ => {
                    pass.set_pipeline(&self.pipelines.plain);
                    2
                }
            };
            pass.set_vertex_buffer(instance_slot, data.instances.buffer.slice(..));
            pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            for run in runs {
                pass.draw_indexed(0..mesh.index_count, 0, run.clone());
            }
            stats.draw_calls += runs.len() as u32;
            stats.triangles += triangles * u64::from(seen);
            stats.scene.instances += u64::from(seen);
        }
        stats.scene.draws = u64::from(stats.draw_calls);
        stats.scene.triangles = stats.triangles;
        stats
    }
}
