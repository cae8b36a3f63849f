//! The HUD: frame rate and a frame-time graph, CPU time per stage, GPU time per pass,
//! the player's state, the trigger zone it stands in and the keys.

use std::collections::VecDeque;

use bevy_ecs::prelude::*;

use crate::game::systems::physics::TriggerContacts;
use crate::game::{Body, Grounded, Player, Settings, Velocity};
use crate::render::culling::CullStats;

/// Seconds of frame times the graph keeps.
pub const HISTORY_SECONDS: f32 = 5.0;

/// The numbers the HUD shows, gathered by the frame loop.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HudStats {
    /// Recent frame times, ms, oldest first (at most [`HISTORY_SECONDS`] of them).
    pub frame_ms: VecDeque<f32>,
    /// CPU milliseconds of the last frame per stage.
    pub cpu_ms: Vec<(&'static str, f64)>,
    /// GPU milliseconds per pass; `None` when the adapter has no timestamp queries.
    pub gpu_ms: Option<Vec<(&'static str, f64)>>,
    /// Feet position, m.
    pub position: [f64; 3],
    /// Velocity, m/s.
    pub velocity: [f64; 3],
    /// Standing on something.
    pub grounded: bool,
    /// The trigger zones the player is in (entity ids), empty when none.
    pub zones: Vec<String>,
    /// What the last frame's scene pass and shadow maps drew and culled.
    pub culling: Option<(CullStats, CullStats)>,
    /// The window's F5 recording line, shown with the HUD off too.
    pub recording: Option<RecordLine>,
}

/// What the F5 line at the top of the window says.
#[derive(Clone, Debug, PartialEq)]
pub enum RecordLine {
    /// Recording, this many simulated seconds so far.
    Recording(f64),
    /// The last recording went to this file (shown for a few seconds).
    Saved(String),
    /// The last recording could not be written, for this reason.
    Failed(String),
}

impl HudStats {
    /// Appends a frame time, dropping the oldest past [`HISTORY_SECONDS`].
    pub fn push_frame(&mut self, ms: f32) {
        if !ms.is_finite() || ms < 0.0 {
            return;
        }
        self.frame_ms.push_back(ms);
        let mut total: f32 = self.frame_ms.iter().sum();
        while total > HISTORY_SECONDS * 1e3 && self.frame_ms.len() > 1 {
            total -= self.frame_ms.pop_front().unwrap_or(0.0);
        }
    }

    /// Copies the player's physics state and trigger zones from `world`.
    pub fn read_player(&mut self, world: &mut World) {
        let mut query = world.query_filtered::<
            (&Body, &Velocity, &Grounded, Option<&TriggerContacts>),
            With<Player>,
        >();
        if let Some((body, v, g, zones)) = query.iter(world).next() {
            self.position = body.position.to_array();
            self.velocity = v.0.to_array();
            self.grounded = g.0;
            self.zones = zones.map_or_else(Vec::new, |z| {
                z.0.iter().map(|e| format!("trigger {e}")).collect()
            });
        }
    }

    /// Frames per second over the kept history (0 with none).
    pub fn fps(&self) -> f32 {
        let total: f32 = self.frame_ms.iter().sum();
        if total > 0.0 {
            self.frame_ms.len() as f32 * 1e3 / total
        } else {
            0.0
        }
    }
}

/// Draws the HUD in the top-left corner.
pub fn show(ctx: &egui::Context, stats: &HudStats, settings: &Settings) {
    egui::Window::new("HUD")
        .title_bar(false)
        .anchor(egui::Align2::LEFT_TOP, [8.0, 8.0])
        .resizable(false)
        .interactable(false)
        .show(ctx, |ui| {
            let last = stats.frame_ms.back().copied().unwrap_or(0.0);
            ui.monospace(format!("{:5.1} fps  {last:6.1} ms", stats.fps()));
            graph(ui, &stats.frame_ms);
            let cpu: Vec<String> = stats
                .cpu_ms
                .iter()
                .map(|(n, ms)| format!("{n} {ms:.2}"))
                .collect();
            ui.monospace(format!("CPU ms: {}", cpu.join("  ")));
            match &stats.gpu_ms {
                Some(passes) => {
                    let gpu: Vec<String> = passes
                        .iter()
                        .map(|(n, ms)| format!("{n} {ms:.2}"))
                        .collect();
                    ui.monospace(format!("GPU ms: {}", gpu.join("  ")));
                }
                None => {
                    ui.monospace("GPU ms: no timestamp queries on this adapter");
                }
            }
            let [x, y, z] = stats.position;
            let [vx, vy, vz] = stats.velocity;
            ui.monospace(format!(
                "pos ({x:.2}, {y:.2}, {z:.2})  vel ({vx:.2}, {vy:.2}, {vz:.2})"
            ));
            let zone = if stats.zones.is_empty() {
                "none".to_string()
            } else {
                stats.zones.join(", ")
            };
            let ground = if stats.grounded {
                "grounded"
            } else {
                "airborne"
            };
            ui.monospace(format!("{ground}  zone: {zone}"));
            if let Some((scene, shadows)) = stats.culling {
                ui.monospace(culling_line("scene", scene));
                ui.monospace(culling_line("shadows", shadows));
            }
            ui.monospace(format!(
                "exposure {:.2} (Q/E)  cloud range {:.0} m (1/2)",
                settings.exposure, settings.cloud_range
            ));
            ui.small("WASD walk · mouse look · Space jump · F1 settings · F3 HUD · Esc cursor");
        });
}

/// The F5 line, at the top centre where neither the HUD, the panel nor the problem
/// list covers it: a red dot and the seconds while recording, then where it went.
pub fn show_recording(ctx: &egui::Context, line: &RecordLine) {
    // One area per kind of line: a new area is sized before it is shown, so a longer
    // line is centred from its first frame instead of spilling off the right edge.
    let id = match line {
        RecordLine::Recording(_) => "recording",
        RecordLine::Saved(_) => "recording saved",
        RecordLine::Failed(_) => "recording failed",
    };
    egui::Area::new(egui::Id::unique(id))
        .anchor(egui::Align2::CENTER_TOP, [0.0, 8.0])
        // Text only: a click there still grabs the cursor for the game.
        .interactable(false)
        .show(ctx, |ui| {
            egui::Frame::new()
                .fill(egui::Color32::from_black_alpha(160))
                .corner_radius(4.0)
                .inner_margin(egui::Margin::symmetric(8, 4))
                .show(ui, |ui| {
                    ui.horizontal(|ui| match line {
                        RecordLine::Recording(seconds) => {
                            let red = egui::Color32::from_rgb(230, 40, 40);
                            // Painted, not the ● character: egui's fonts may lack it.
                            let (dot, _) = ui
                                .allocate_exact_size(egui::vec2(12.0, 12.0), egui::Sense::hover());
                            ui.painter().circle_filled(dot.center(), 5.0, red);
                            let text = egui::RichText::new(format!("REC {seconds:.1} s"))
                                .monospace()
                                .color(egui::Color32::WHITE);
                            ui.label(text);
                        }
                        RecordLine::Saved(path) => {
                            let text = egui::RichText::new(format!("saved {path}"))
                                .monospace()
                                .color(egui::Color32::from_rgb(160, 230, 160));
                            ui.label(text);
                        }
                        RecordLine::Failed(why) => {
                            let text = egui::RichText::new(format!("recording not saved: {why}"))
                                .monospace()
                                .color(egui::Color32::from_rgb(255, 170, 60));
                            ui.label(text);
                        }
                    });
                });
        });
}

/// Frame times as a line, 0 at the bottom, the slowest kept frame at the top.
fn graph(ui: &mut egui::Ui, frame_ms: &VecDeque<f32>) {
    let size = egui::vec2(ui.available_width().max(240.0), 48.0);
    let (response, painter) = ui.allocate_painter(size, egui::Sense::hover());
    let rect = response.rect;
    painter.rect_filled(rect, 2.0, egui::Color32::from_black_alpha(120));
    let peak = frame_ms.iter().copied().fold(1.0_f32, f32::max);
    let n = frame_ms.len().max(2) - 1;
    let points: Vec<egui::Pos2> = frame_ms
        .iter()
        .enumerate()
        .map(|(i, ms)| {
            let x = rect.left() + rect.width() * i as f32 / n as f32;
            let y = rect.bottom() - rect.height() * (ms / peak).clamp(0.0, 1.0);
            egui::pos2(x, y)
        })
        .collect();
    if points.len() >= 2 {
        let stroke = egui::Stroke::new(1.5, egui::Color32::from_rgb(120, 220, 120));
        painter.add(egui::Shape::line(points, stroke));
    }
    painter.text(
        rect.left_top() + egui::vec2(4.0, 2.0),
        egui::Align2::LEFT_TOP,
        format!("{peak:.0} ms"),
        egui::FontId::monospace(10.0),
        egui::Color32::GRAY,
    );
}

/// One HUD line: what a view drew and how many instances culling left out.
fn culling_line(what: &str, c: CullStats) -> String {
    // One short line: the HUD is a narrow window.
    let all = c.instances + c.instances_culled;
    format!(
        "{what}: {} draws, {} tris, {}/{all} culled",
        c.draws, c.triangles, c.instances_culled
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn history_keeps_five_seconds_and_ignores_bad_times() {
        let mut stats = HudStats::default();
        for _ in 0..1000 {
            stats.push_frame(10.0);
        }
        assert_eq!(stats.frame_ms.len(), 500, "5 s of 10 ms frames");
        assert!((stats.fps() - 100.0).abs() < 1e-3);
        stats.push_frame(f32::NAN);
        stats.push_frame(-1.0);
        assert_eq!(stats.frame_ms.len(), 500);
        stats.push_frame(60_000.0);
        assert_eq!(
            stats.frame_ms.len(),
            1,
            "a 1 minute stall keeps just itself"
        );
        assert_eq!(HudStats::default().fps(), 0.0);
    }
}
