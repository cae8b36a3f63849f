use glam::Vec3;

use super::*;
use crate::game::input::Input;
use crate::game::{Body, Game, Hitbox, Look, Settings, Transform, player_bundle};

const KEYS: [Key; 5] = [Key::W, Key::A, Key::D, Key::Space, Key::E];

/// A small deterministic generator (the same stream on every run).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> u32 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1);
        (self.0 >> 33) as u32
    }

    fn below(&mut self, n: u32) -> u32 {
        self.next() % n
    }
}

/// One frame of play: key changes in order, mouse motion, dt.
type Frame = (Vec<(Key, bool)>, Vec2, f64);

/// `frames` frames of random play: per key at most one change a frame, or a tap.
fn random_play(frames: u32, seed: u64) -> Vec<Frame> {
    let mut rng = Lcg(seed);
    let mut held = std::collections::BTreeSet::new();
    (0..frames)
        .map(|_| {
            let mut changes = Vec::new();
            for key in KEYS {
                match rng.below(12) {
                    0 if held.insert(key) => changes.push((key, true)),
                    1 if held.remove(&key) => changes.push((key, false)),
                    2 if !held.contains(&key) => {
                        changes.push((key, true));
                        changes.push((key, false));
                    }
                    _ => {}
                }
            }
            let mouse = if rng.below(3) == 0 {
                Vec2::new(rng.below(41) as f32 - 20.0, rng.below(21) as f32 - 10.0)
            } else {
                Vec2::ZERO
            };
            let dt = [1.0 / 144.0, 1.0 / 60.0, 1.0 / 30.0, 0.05][rng.below(4) as usize];
            (changes, mouse, dt)
        })
        .collect()
}

fn feed(input: &mut Input, (changes, mouse, _): &Frame) {
    for &(key, down) in changes {
        if down {
            input.press(key)
        } else {
            input.release(key)
        }
    }
    input.add_mouse_delta(*mouse);
}

/// Gives `recorder` one frame of play.
fn record_frame(recorder: &mut Recorder, (changes, mouse, dt): &Frame) {
    for &(key, down) in changes {
        if down {
            recorder.press(key)
        } else {
            recorder.release(key)
        }
    }
    recorder.mouse(*mouse);
    recorder.end_frame(*dt);
}

/// A game of a floor and the player standing at the origin.
fn world_with_player() -> Game {
    let mut game = Game::new(Settings::default());
    let floor = Transform::from_translation(Vec3::new(0.0, -0.5, 0.0))
        .with_scale(Vec3::new(40.0, 1.0, 40.0));
    game.world.spawn((
        floor,
        Hitbox {
            scale: Vec3::ONE,
            solid: true,
        },
    ));
    game.world.spawn(player_bundle(Vec3::ZERO, 0.0, 0.0));
    game
}

fn record(play: &[Frame]) -> InputScript {
    let mut recorder = Recorder::new([]);
    for played in play {
        record_frame(&mut recorder, played);
    }
    assert_eq!(recorder.frames() as usize, play.len());
    recorder.finish()
}

#[test]
fn a_recording_replays_every_frame_s_input_exactly() {
    let play = random_play(600, 7);
    let script = record(&play);
    // Through RON and back, as a file would be.
    let text = ron::to_string(&script).expect("written");
    let script = InputScript::parse(&text).expect("the recording parses");
    let (mut lived, mut replayed) = (Input::default(), Input::default());
    for (frame, played) in play.iter().enumerate() {
        feed(&mut lived, played);
        script.apply(frame as u32, &mut replayed);
        assert_eq!(replayed, lived, "frame {frame}");
        assert_eq!(script.dt_of(frame as u32, 0.0), played.2);
        lived.clear_frame_events();
        replayed.clear_frame_events();
    }
}

#[test]
fn a_replayed_game_ends_where_the_played_one_did() {
    let play = random_play(900, 11);
    let script = record(&play);
    let run = |frames: &mut dyn FnMut(u32, &mut Game) -> f64| {
        let mut game = world_with_player();
        for frame in 0..play.len() as u32 {
            game.input_mut().cursor_grabbed = true;
            let dt = frames(frame, &mut game);
            game.frame(dt);
        }
        let mut q = game.world.query::<(&Body, &Look)>();
        let (body, look) = q.single(&game.world).expect("one player");
        (*body, *look)
    };
    let lived = run(&mut |frame, game| {
        let played = &play[frame as usize];
        feed(&mut game.input_mut(), played);
        played.2
    });
    let replayed = run(&mut |frame, game| {
        script.apply(frame, &mut game.input_mut());
        script.dt_of(frame, 1.0 / 60.0)
    });
    assert!(
        lived.0.position.length() > 1.0 && lived.1.yaw != 0.0,
        "the play walked and looked: {lived:?}"
    );
    assert_eq!(replayed, lived, "the same body (f64) and look, bit for bit");
}

#[test]
fn a_recording_begun_mid_play_replays_from_where_it_began() {
    let play = random_play(500, 23);
    let (begin, end) = (240usize, play.len());
    let state = |game: &mut Game| {
        let mut q = game.world.query::<(&Body, &Look)>();
        let (body, look) = q.single(&game.world).expect("one player");
        (*body, *look)
    };
    // Played live; the recording starts at `begin` with the keys then held.
    let mut live = world_with_player();
    let mut held = std::collections::BTreeSet::new();
    let mut recorder = None;
    let mut start = None;
    for (frame, played) in play.iter().enumerate() {
        if frame == begin {
            start = PlayStart::capture(&mut live.world);
            recorder = Some(Recorder::new(held.iter().copied()));
        }
        live.input_mut().cursor_grabbed = true;
        feed(&mut live.input_mut(), played);
        if let Some(r) = recorder.as_mut() {
            record_frame(r, played);
        }
        for &(key, down) in &played.0 {
            if down {
                held.insert(key);
            } else {
                held.remove(&key);
            }
        }
        live.frame(played.2);
    }
    let lived = state(&mut live);
    let mut script = recorder.expect("recording").finish();
    script.start = start;
    assert_eq!(script.dts.len(), end - begin);
    // Replayed in a fresh game from the recorded start.
    let mut replay = world_with_player();
    let restored = script.start.as_ref().expect("a start").restore(&mut replay);
    assert!(restored);
    for frame in 0..script.dts.len() as u32 {
        replay.input_mut().cursor_grabbed = true;
        script.apply(frame, &mut replay.input_mut());
        replay.frame(script.dt_of(frame, 0.0));
    }
    assert_eq!(
        state(&mut replay),
        lived,
        "the same body and look, bit for bit"
    );
}

#[test]
fn keys_held_and_a_press_pending_at_the_start_replay_as_they_were() {
    let settle = |game: &mut Game| {
        for _ in 0..30 {
            game.frame(1.0 / 60.0);
        }
    };
    let mut live = world_with_player();
    settle(&mut live);
    // E held (its presses change the exposure) and Space tapped in a frame that steps
    // nothing: the next step jumps.
    live.input_mut().press(Key::E);
    settle(&mut live);
    live.input_mut().press(Key::Space);
    live.input_mut().release(Key::Space);
    live.frame(0.0);
    let start = PlayStart::capture(&mut live.world).expect("a player");
    assert_eq!(
        (start.held.clone(), start.pending.clone()),
        (vec![Key::E], vec![Key::Space])
    );
    let mut recorder = Recorder::new([Key::E]);
    for _ in 0..20 {
        live.frame(1.0 / 60.0);
        recorder.end_frame(1.0 / 60.0);
    }
    let mut script = recorder.finish();
    script.start = Some(start);
    let text = ron::to_string(&script).expect("written");
    let script = InputScript::parse(&text).expect("parses");
    let mut replay = world_with_player();
    assert!(script.start.as_ref().expect("a start").restore(&mut replay));
    for frame in 0..script.dts.len() as u32 {
        script.apply(frame, &mut replay.input_mut());
        replay.frame(script.dt_of(frame, 0.0));
    }
    let lived = PlayStart::capture(&mut live.world);
    assert!(
        lived.as_ref().is_some_and(|s| s.position.y > 0.1),
        "it jumped"
    );
    assert_eq!(PlayStart::capture(&mut replay.world), lived, "bit for bit");
    // The replay starts from the default settings, not the live game's raised ones.
    let exposure = replay.world.resource::<Settings>().exposure;
    assert_eq!(
        exposure,
        Settings::default().exposure,
        "E was not pressed again"
    );
}
