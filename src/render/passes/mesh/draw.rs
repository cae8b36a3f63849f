//! Recording the forward pass's draws: the depth prepass and the lit batches.

use super::{DrawStats, MeshPass};
use crate::render::extract::{BatchKind, RenderScene};

impl MeshPass {
    /// Records the prepass: every batch's depth, one pipeline for all.
    pub(super) fn draw_depth(&self, pass: &mut wgpu::RenderPass<'_>, scene: &RenderScene) {
        pass.set_pipeline(&self.pipelines.depth);
        pass.set_bind_group(0, &self.frame_group, &[]);
        pass.set_vertex_buffer(1, self.instance_buffer.slice(..));
        for batch in &scene.batches {
            // Exactly the batches `draw` shades: depth without colour would be a hole.
            let Some(mesh) = self.meshes.get(batch.shape) else {
                continue;
            };
            if !self.materials.has(batch.material) {
                continue;
            }
            pass.set_vertex_buffer(0, mesh.positions.slice(..));
            pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            let instances = batch.first_instance..batch.first_instance + batch.count;
            pass.draw_indexed(0..mesh.index_count, 0, instances);
        }
    }

    /// Records one instanced draw per batch.
    pub(super) fn draw(&self, pass: &mut wgpu::RenderPass<'_>, scene: &RenderScene) -> DrawStats {
        let mut stats = DrawStats::default();
        pass.set_bind_group(0, &self.frame_group, &[]);
        for batch in &scene.batches {
            let Some(mesh) = self.meshes.get(batch.shape) else {
                continue;
            };
            if !self.materials.bind(pass, batch.material) {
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
