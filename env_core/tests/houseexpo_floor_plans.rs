//! `HouseExpo` floor plans (`*.json`: `verts`, `bbox`, `room_num`, `room_category`) load as map
//! files: the outline polygon is rasterized at the resolution given (inside free, outside
//! wall, a wall border around it), with the size limits of every map file and errors that name
//! the key and never quote the file.

use std::path::PathBuf;

use env_core::world::{load_map_file, load_resampled, GroundTruth};
use env_core::CoreError;

mod common;
use common::write;

fn folder(name: &str) -> PathBuf {
    common::fresh_dir("houseexpo", name)
}

/// An L-shaped house as `HouseExpo` writes one: 6 × 6 m with the 3 × 3 m top-right quarter cut
/// away, two rooms.
const L_HOUSE: &str = r#"{"id": "0a1b2c3d4e5f", "room_num": 2,
  "bbox": {"min": [0.0, 0.0], "max": [6.0, 6.0]},
  "verts": [[0.0, 0.0], [6.0, 0.0], [6.0, 3.0], [3.0, 3.0], [3.0, 6.0], [0.0, 6.0]],
  "room_category": {"kitchen": [[0.0, 0.0, 3.0, 3.0]], "bedroom": [[3.0, 0.0, 6.0, 3.0]],
                    "corridor": [[0.0, 3.0, 3.0, 6.0]]}}"#;

/// Whether the cell whose centre is nearest to (x, y) metres is free.
fn free_at(gt: &GroundTruth, x: f64, y: f64) -> bool {
    let spec = gt.spec();
    let [ox, oy] = spec.origin();
    let r = spec.resolution();
    // A cell index of a small test grid: a whole number far below 2^53.
    #[allow(clippy::cast_possible_truncation)]
    let cell = |v: f64| usize::try_from(((v / r) - 0.5).round() as i64).unwrap();
    let (ix, iy) = (cell(x - ox), cell(y - oy));
    !gt.is_occupied(ix, iy)
}

fn free_cells(gt: &GroundTruth) -> usize {
    gt.occupied().iter().filter(|&&o| !o).count()
}

#[test]
fn an_l_shaped_house_is_rasterized_at_the_resolution_given() {
    let dir = folder("l");
    let p = write(&dir, "house.json", L_HOUSE);
    let gt = load_map_file(&p, 0.5).expect("a HouseExpo plan loads");
    let spec = gt.spec();
    // 6 m is 12 cells, plus a border of 2 wall cells on each side.
    assert_eq!((spec.width(), spec.height()), (16, 16), "12 cells of outline and the border");
    assert_eq!(spec.resolution().to_bits(), 0.5f64.to_bits(), "the resolution given");
    assert_eq!(spec.origin().map(f64::to_bits), [-1.0f64, -1.0].map(f64::to_bits));
    // 27 m² of floor in cells of 0.25 m².
    assert_eq!(free_cells(&gt), 108, "the L's area in cells");
    assert!(free_at(&gt, 1.25, 1.25) && free_at(&gt, 5.75, 0.25) && free_at(&gt, 0.25, 5.75));
    assert!(!free_at(&gt, 4.75, 4.75), "the cut-away quarter is wall");
    assert!(!free_at(&gt, -0.75, 2.25) && !free_at(&gt, 6.25, 1.25), "the border is wall");
    for ix in 0..16 {
        assert!(gt.is_occupied(ix, 0) && gt.is_occupied(ix, 15), "border rows are wall");
    }
    // Finer cells, the same house.
    let fine = load_map_file(&p, 0.25).unwrap();
    assert_eq!((fine.spec().width(), free_cells(&fine)), (28, 432), "4× the cells of floor");
}

#[test]
fn a_concave_outline_keeps_its_notch() {
    let dir = folder("u");
    // A U: 5 × 4 m with a 3 × 3 m notch open at the top, written clockwise.
    let u = r#"{"verts": [[0, 4], [1, 4], [1, 1], [4, 1], [4, 4], [5, 4], [5, 0], [0, 0]],
                "bbox": {"min": [0, 0], "max": [5, 4]}, "room_num": 1,
                "room_category": {"living_room": [[0, 0, 5, 4]]}}"#;
    let gt = load_map_file(&write(&dir, "u.json", u), 0.25).unwrap();
    assert_eq!(free_cells(&gt), 176, "11 m² in cells of 1/16 m²");
    assert!(!free_at(&gt, 2.5, 2.5), "the notch is wall");
    assert!(free_at(&gt, 0.5, 3.5) && free_at(&gt, 4.5, 3.5) && free_at(&gt, 2.5, 0.5));
    // Plans away from the origin keep their coordinates.
    let far = r#"{"verts": [[100, 50], [104, 50], [104, 53], [100, 53]]}"#;
    let gt = load_map_file(&write(&dir, "far.json", far), 0.5).unwrap();
    assert_eq!(gt.spec().origin().map(f64::to_bits), [99.0f64, 49.0].map(f64::to_bits));
    assert!(free_at(&gt, 102.0, 51.5) && !free_at(&gt, 99.25, 51.5));
    // Through the dataset loader: resampled to the world's cells like any map file.
    let map = load_resampled(&dir.join("u.json"), 0.5, 0.25).unwrap();
    assert_eq!(map.spec().resolution().to_bits(), 0.5f64.to_bits());
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn malformed_plans_name_the_key_and_quote_nothing() {
    let dir = folder("bad");
    let many: Vec<String> = (0..10_001).map(|i| format!("[{i}, {}]", i % 2)).collect();
    let many = format!(r#"{{"verts": [{}]}}"#, many.join(", "));
    let cases = [
        (r#"{"verts": [[0, 0], [1, 0], SECRET]}"#.to_owned(), "JSON syntax error at line 1"),
        (r#"{"verts": "SECRET-TOKEN"}"#.to_owned(), "key `verts` is missing or of the wrong type"),
        (r#"{"verts": [[0, 0], [1, "SECRET"], [1, 1]]}"#.to_owned(), "key `verts[1][1]`"),
        (r#"{"bbox": {"min": [0, 0], "max": [1, 1]}}"#.to_owned(), "missing required key `verts`"),
        (r#"{"verts": [[0, 0], [1, 1]]}"#.to_owned(), "at least 3 points, got 2"),
        (r#"{"verts": [[0, 0], [1e300, 0], [1, 1]]}"#.to_owned(), "key `verts[1]`: coordinates"),
        (
            r#"{"verts": [[0, 0], [4, 0], [4, 4]], "bbox": {"min": [5, 0], "max": [1, 1]}}"#
                .to_owned(),
            "key `bbox`",
        ),
        (
            r#"{"verts": [[0, 0], [4, 0], [4, 4]], "bbox": {"min": [0, 0]}}"#.to_owned(),
            "missing required key `max` in key `bbox`",
        ),
        (
            r#"{"verts": [[0, 0], [4, 0], [4, 4]], "room_category": {"hall": [[3, 0, 1, 1]]}}"#
                .to_owned(),
            "key `room_category.hall[0]`",
        ),
        (r#"{"verts": [[0, 0], [4, 0], [4, 4]], "room_num": -1}"#.to_owned(), "key `room_num`"),
        (r#"{"verts": [[0, 0], [4, 0], [4, 4]]} SECRET"#.to_owned(), "text after the end"),
        (r#"{"verts": [[0, 0], [0.01, 0], [0, 0.01]]}"#.to_owned(), "less than one cell"),
        (r#"{"verts": [[0, 0], [900000, 0], [0, 900000]]}"#.to_owned(), "exceeds the limit"),
        (many, "over the limit of 10000"),
        (String::new(), "file is empty"),
        ("[1, 2, 3]".to_owned(), "the document must be a JSON object"),
        (
            r#"{"verts": [[0, 0], [4, 0], [4, 4]], "room_num": 2, "room_num": 3}"#.to_owned(),
            "room_num",
        ),
    ];
    for (i, (text, want)) in cases.iter().enumerate() {
        let p = write(&dir, &format!("bad{i}.json"), text);
        let message = match load_map_file(&p, 0.1) {
            Err(CoreError::MapFile { message, .. }) => message,
            Err(other) => panic!("case {i}: expected a map file error, got {other}"),
            Ok(_) => panic!("case {i}: expected the plan refused, it loaded"),
        };
        assert!(message.contains(want), "case {i}: expected `{want}` in `{message}`");
        assert!(!message.contains("SECRET"), "case {i}: expected no file content in `{message}`");
        assert!(message.len() < 400, "case {i}: expected a short message, got `{message}`");
    }
    let _ = std::fs::remove_dir_all(dir);
}
