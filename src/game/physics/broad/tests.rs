use super::*;
use proptest::prelude::*;
use std::collections::BTreeMap;

fn b(min: [f32; 3], max: [f32; 3]) -> Aabb {
    Aabb::new(Vec3::from(min), Vec3::from(max))
}

fn cube(min: f32, size: f32) -> Aabb {
    Aabb::new(Vec3::splat(min), Vec3::splat(min + size))
}

/// Boxes on each level, then in the list of boxes too big for any.
fn counts(bp: &BroadPhase<u32>) -> Vec<usize> {
    bp.lists.iter().map(Vec::len).collect()
}

fn found(bp: &BroadPhase<u32>, region: &Aabb) -> Vec<u32> {
    let mut out = vec![99]; // stale content must be cleared
    bp.query(region, &mut out);
    out
}

#[test]
fn floor_to_cells_matches_floor_everywhere() {
    let values = [
        0.0,
        -0.0,
        0.5,
        -0.5,
        1.0,
        -1.0,
        1.5,
        -1.5,
        2.999_999_8,
        -2.999_999_8,
        1e-30,
        -1e-30,
        8_388_607.5,
        -8_388_607.5,
        2.1e9,
        -2.1e9,
        3e9,
        -3e9,
        1e38,
        -1e38,
        f32::MAX,
        f32::MIN,
        f32::NAN,
    ];
    for v in values {
        let want = Vec3::splat(v).floor().as_ivec3();
        assert_eq!(floor_to_cells(Vec3::splat(v)), want, "{v}");
    }
}

#[test]
fn cell_size_is_validated() {
    for bad in [0.0, -1.0, f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        assert_eq!(BroadPhase::<u32>::new(bad).cell_size(), DEFAULT_CELL_SIZE);
    }
    let sizes = [1e-9, 1e9, 2.5].map(|s| BroadPhase::<u32>::new(s).cell_size());
    assert_eq!(sizes, [MIN_CELL_SIZE, MAX_CELL_SIZE, 2.5]);
}

#[test]
fn empty_zero_size_and_non_finite_regions() {
    let mut bp = BroadPhase::new(4.0);
    let point = cube(1.0, 0.0);
    assert!(found(&bp, &point).is_empty(), "empty structure");
    bp.insert(1, cube(0.0, 2.0));
    assert_eq!(found(&bp, &point), [1], "a zero-size region inside a box");
    assert_eq!(
        found(&bp, &cube(2.0, 0.0)),
        [1],
        "a point on the corner touches"
    );
    assert!(found(&bp, &b([f32::NAN, 0.0, 0.0], [1.0; 3])).is_empty());
    let everything = Aabb::new(Vec3::NEG_INFINITY, Vec3::INFINITY);
    assert!(
        found(&bp, &everything).is_empty(),
        "infinite region rejected"
    );
}

#[test]
fn touching_across_a_cell_boundary_is_found() {
    let mut bp = BroadPhase::new(4.0);
    // The box ends exactly on the x = 4 cell boundary; the region starts there.
    bp.insert(7, b([2.0, 0.0, 0.0], [4.0, 1.0, 1.0]));
    assert_eq!(found(&bp, &b([4.0, 0.0, 0.0], [5.0, 1.0, 1.0])), [7]);
    assert!(found(&bp, &b([4.001, 0.0, 0.0], [5.0, 1.0, 1.0])).is_empty());
    // Negative coordinates floor towards −∞: −4.5 is in cell −2, −4 in cell −1.
    bp.insert(8, cube(-4.5, 0.5));
    assert_eq!(found(&bp, &cube(-4.0, 0.1)), [8]);
}

#[test]
fn faces_stored_negated_still_touch_exactly() {
    // Listings keep −max.x, −max.z: a face at 0 against a region face at −0 (and
    // the reverse) must still touch, and a gap of one ulp must not.
    let mut bp = BroadPhase::new(4.0);
    bp.insert(1, b([-1.0, 0.0, -1.0], [0.0, 1.0, 0.0]));
    bp.insert(2, b([-0.0, 0.0, -0.0], [1.0, 1.0, 1.0]));
    assert_eq!(found(&bp, &b([-0.0, 0.5, -0.0], [0.5, 0.6, 0.5])), [1, 2]);
    assert_eq!(found(&bp, &b([-0.5, 0.5, -0.5], [0.0, 0.6, 0.0])), [1, 2]);
    let ulp = f32::from_bits(1);
    assert_eq!(found(&bp, &b([ulp, 0.5, ulp], [0.5, 0.6, 0.5])), [2]);
    assert_eq!(found(&bp, &b([-0.5, 0.5, -0.5], [-ulp, 0.6, -ulp])), [1]);
}

#[test]
fn large_boxes_go_to_coarser_levels_and_only_giants_to_the_list() {
    let mut bp = BroadPhase::new(4.0);
    let floor = b([-30.0, -0.2, -30.0], [30.0, 0.0, 30.0]);
    bp.insert(1, floor);
    bp.insert(2, b([-5e3, -1.0, -5e3], [5e3, -0.5, 5e3]));
    bp.insert(3, b([1.0, 0.0, 1.0], [2.0, 1.0, 2.0]));
    bp.insert(4, b([-1e6, -1.0, -1e6], [1e6, 0.0, 1e6]));
    assert_eq!(
        counts(&bp),
        [1, 1, 0, 0, 1, 0, 1],
        "crate, floor, 10 km, 2000 km"
    );
    assert!(
        bp.cells.len() <= 1 + 8 + 4,
        "no box is listed in thousands of cells"
    );
    let feet = b([0.5, 0.0, 0.5], [1.1, 1.8, 1.1]);
    assert_eq!(found(&bp, &feet), [1, 3, 4]);
    assert_eq!(found(&bp, &b([4e3, -0.8, 4e3], [4e3, -0.7, 4e3])), [2, 4]);
    // Shrinking the floor moves it to the finest level; growing it moves it back.
    bp.update(1, cube(-1.0, 1.0));
    assert_eq!((counts(&bp)[1], found(&bp, &feet)), (0, vec![3, 4]));
    bp.update(1, floor);
    assert_eq!((counts(&bp)[1], found(&bp, &feet)), (1, vec![1, 3, 4]));
    assert!(bp.remove(2) && bp.remove(4));
    assert_eq!(counts(&bp), [1, 1, 0, 0, 0, 0, 0]);
}

#[test]
fn one_level_keeps_large_boxes_in_the_scanned_list() {
    let mut bp = BroadPhase::with_levels(4.0, 1);
    bp.insert(1, b([-30.0, -0.2, -30.0], [30.0, 0.0, 30.0]));
    bp.insert(3, b([1.0, 0.0, 1.0], [2.0, 1.0, 2.0]));
    assert_eq!(counts(&bp), [1, 1], "the floor is in the scanned list");
    assert_eq!(found(&bp, &b([0.5, 0.0, 0.5], [1.1, 1.8, 1.1])), [1, 3]);
    assert_eq!(counts(&BroadPhase::<u32>::with_levels(4.0, 99)).len(), 7);
    assert_eq!(counts(&BroadPhase::<u32>::with_levels(4.0, 0)).len(), 2);
}

#[test]
fn non_finite_boxes_are_rejected() {
    let mut bp = BroadPhase::new(4.0);
    bp.insert(1, b([0.0, f32::NAN, 0.0], [1.0; 3]));
    assert_eq!((bp.len(), bp.get(1)), (0, None));
    bp.insert(2, cube(0.0, 1.0));
    bp.insert(2, Aabb::new(Vec3::ZERO, Vec3::splat(f32::INFINITY)));
    assert_eq!(
        bp.get(2),
        None,
        "a non-finite replacement drops the old box"
    );
    assert!(bp.is_empty() && bp.cells.is_empty());
}

#[test]
fn small_box_at_one_hundred_kilometres() {
    let mut bp = BroadPhase::new(4.0);
    let at = Vec3::new(1e5, 3.0, -1e5);
    bp.insert(5, Aabb::new(at, at + Vec3::splat(0.05)));
    let player = Aabb::new(at - Vec3::new(0.6, 0.0, 0.6), at + Vec3::Y * 1.8);
    assert_eq!(found(&bp, &player), [5]);
    let far_corner = Aabb::new(at + Vec3::splat(0.05), at + Vec3::splat(0.05));
    assert_eq!(found(&bp, &far_corner), [5]);
    assert_eq!(found(&bp, &player.swept(Vec3::X * -2.0)), [5]);
}

#[test]
fn insert_replace_update_remove() {
    let mut bp = BroadPhase::new(1.0);
    bp.insert(1, cube(0.0, 0.5));
    bp.insert(1, cube(10.0, 0.5));
    assert_eq!(bp.len(), 1);
    assert!(found(&bp, &cube(0.0, 0.5)).is_empty(), "old cells emptied");
    let cells_before = bp.cells.len();
    bp.update(1, cube(10.1, 0.5));
    assert_eq!(bp.cells.len(), cells_before, "same cells: nothing relinked");
    assert_eq!(bp.get(1), Some(cube(10.1, 0.5)));
    assert!(found(&bp, &cube(10.0, 0.05)).is_empty(), "copies moved");
    bp.update(1, cube(10.7, 0.5));
    assert_eq!(found(&bp, &cube(11.0, 0.1)), [1]);
    assert!(bp.remove(1) && !bp.remove(1));
    assert!(bp.is_empty() && bp.cells.is_empty() && bp.get(1).is_none());
}

#[test]
fn boxes_spanning_many_cells_are_reported_once() {
    let mut bp = BroadPhase::new(1.0);
    bp.insert(3, cube(-1.5, 3.0));
    bp.insert(1, cube(-0.2, 0.4));
    assert_eq!(found(&bp, &cube(-2.0, 4.0)), [1, 3]);
    // A region of a billion cells takes the test-every-box path: same answer.
    assert_eq!(found(&bp, &cube(-500.0, 1000.0)), [1, 3]);
}

#[test]
fn a_bulk_load_after_everything_was_removed_starts_clean() {
    // A scene reload: every hitbox despawned, then the new scene loaded in one batch.
    let mut bp = BroadPhase::new(4.0);
    bp.extend((0..50u32).map(|i| (i, cube(i as f32 * 0.7, 1.0))));
    bp.insert(99, b([-40.0, -0.2, -40.0], [40.0, 0.0, 40.0]));
    for i in (0..50).chain([99]) {
        assert!(bp.remove(i));
    }
    assert!(bp.is_empty() && bp.cells.is_empty());
    bp.extend((0..20u32).map(|i| (i + 200, cube(-(i as f32) * 1.3, 1.0))));
    assert_eq!(bp.len(), 20);
    assert_eq!(
        found(&bp, &cube(0.0, 40.0)),
        [200],
        "only the new box at the origin"
    );
    assert_eq!(found(&bp, &cube(-6.0, 0.5)).len(), 1);
    // Where the old boxes and the old floor were, nothing is left.
    assert!(found(&bp, &cube(5.0, 20.0)).is_empty());
}

/// Offsets within a cluster; some on half-metre grid lines, so faces touch exactly
/// and land on cell boundaries.
fn offset() -> impl Strategy<Value = f32> {
    prop_oneof![2 => -4.0f32..4.0, 1 => (-8i32..8).prop_map(|v| v as f32 * 0.5)]
}

/// A point near the origin or near ±1e5 m.
fn point() -> impl Strategy<Value = Vec3> {
    let c = prop_oneof![3 => Just(Vec3::ZERO), 1 => Just(Vec3::new(1e5, 0.0, -1e5)),
        1 => Just(Vec3::new(-1e5, 1e5, 1e5))];
    (c, offset(), offset(), offset()).prop_map(|(c, x, y, z)| c + Vec3::new(x, y, z))
}

/// Boxes of 0..4 m (some of zero or half-metre size), slabs up to 20 km, giant
/// slabs up to 4000 km (too big for every level), NaN.
fn any_box() -> impl Strategy<Value = Aabb> {
    let extent = || prop_oneof![6 => 0.0f32..4.0, 1 => Just(0.0), 1 => Just(0.5)];
    let sized = (point(), extent(), extent(), extent())
        .prop_map(|(p, w, h, d)| Aabb::new(p, p + Vec3::new(w, h, d)));
    let reach = prop_oneof![8 => 0.0f32..1e4, 1 => 1e5f32..2e6];
    let slab = (point(), reach, 0.0f32..2.0)
        .prop_map(|(p, r, t)| Aabb::from_center_half_extents(p, Vec3::new(r, t, r)));
    let broken = Just(b([0.0, f32::NAN, 0.0], [1.0; 3]));
    prop_oneof![24 => sized, 3 => slab, 1 => broken]
}

#[derive(Clone, Debug)]
enum Op {
    Insert(u16, Aabb),
    Update(u16, Aabb),
    Remove(u16),
    Query(Aabb),
}

fn op() -> impl Strategy<Value = Op> {
    let wide = (point(), 0.0f32..12.0)
        .prop_map(|(p, r)| Op::Query(Aabb::from_center_half_extents(p, Vec3::splat(r))));
    prop_oneof![
        4 => (0u16..40, any_box()).prop_map(|(i, b)| Op::Insert(i, b)),
        2 => (0u16..40, any_box()).prop_map(|(i, b)| Op::Update(i, b)),
        1 => (0u16..40).prop_map(Op::Remove),
        3 => any_box().prop_map(Op::Query),
        1 => wide,
    ]
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 192,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Random worlds and edits: every query equals the brute-force oracle.
    #[test]
    fn query_matches_brute_force(
        size in prop_oneof![Just(4.0f32), Just(0.5), Just(1.0), Just(37.0), Just(f32::NAN)],
        levels in 1usize..=6,
        ops in prop::collection::vec(op(), 1..80),
    ) {
        let bp = BroadPhase::with_levels(size, levels);
        check_ops(bp, BTreeMap::new(), ops)?;
    }

    /// A bulk load (repeated ids, non-finite boxes, slabs and giants included) answers
    /// as inserting the boxes one by one, and keeps answering so through later edits.
    #[test]
    fn extend_matches_inserting_one_by_one(
        size in prop_oneof![Just(4.0f32), Just(0.5), Just(37.0)],
        levels in 1usize..=6,
        batch in prop::collection::vec((0u16..40, any_box()), 0..60),
        ops in prop::collection::vec(op(), 1..40),
    ) {
        let mut bulk = BroadPhase::with_levels(size, levels);
        bulk.reserve(batch.len());
        bulk.extend(batch.iter().copied());
        let mut model = BTreeMap::new();
        for &(id, b) in &batch {
            if b.is_finite() { model.insert(id, b); } else { model.remove(&id); }
        }
        // A second batch into a filled broad phase goes box by box.
        let mut again = bulk.clone();
        again.extend(batch.iter().rev().copied());
        let mut model_again = model.clone();
        for &(id, b) in batch.iter().rev() {
            if b.is_finite() { model_again.insert(id, b); } else { model_again.remove(&id); }
        }
        check_ops(again, model_again, ops.clone())?;
        check_ops(bulk, model, ops)?;
    }
}

/// Runs `ops` on `bp` and on `model` (what `bp` holds), checking every query against
/// the brute-force oracle, the count after every op, and every id's box at the end.
fn check_ops(
    mut bp: BroadPhase<u16>,
    mut model: BTreeMap<u16, Aabb>,
    ops: Vec<Op>,
) -> Result<(), TestCaseError> {
    let (mut got, mut want) = (Vec::new(), Vec::new());
    for id in 0..40 {
        prop_assert_eq!(bp.get(id), model.get(&id).copied());
    }
    for op in ops {
        match op {
            Op::Insert(id, b) | Op::Update(id, b) => {
                if matches!(op, Op::Insert(..)) {
                    bp.insert(id, b)
                } else {
                    bp.update(id, b)
                }
                if b.is_finite() {
                    model.insert(id, b);
                } else {
                    model.remove(&id);
                }
            }
            Op::Remove(id) => prop_assert_eq!(bp.remove(id), model.remove(&id).is_some()),
            Op::Query(region) => {
                let boxes: Vec<(u16, Aabb)> = model.iter().map(|(&k, &b)| (k, b)).collect();
                bp.query(&region, &mut got);
                brute_force_query(&boxes, &region, &mut want);
                prop_assert_eq!(&got, &want, "region {:?}", region);
            }
        }
        prop_assert_eq!(bp.len(), model.len());
    }
    for id in 0..40 {
        prop_assert_eq!(bp.get(id), model.get(&id).copied());
    }
    Ok(())
}
