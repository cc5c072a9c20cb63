//! Map files: ROS `map_server` YAML + image, or a bare PGM / PNG image; and export to both.
//!
//! Pixel rows run top to bottom in images; the grid's `iy` runs up, so row 0 of an image is the
//! top row `iy = height − 1`. Every malformed input is a [`CoreError::MapFile`] saying what is
//! wrong; sizes are checked before anything large is allocated.

use std::collections::HashMap;
use std::io::{Cursor, Read};
use std::path::{Path, PathBuf};

use super::GroundTruth;
use crate::error::{CoreError, Result};
use crate::geometry::{GridSpec, MAX_CELLS, MAX_ORIGIN};
use crate::schema::shown;

/// Largest map file (YAML or image) accepted, in bytes: 64 MiB.
pub const MAX_MAP_FILE_BYTES: u64 = 64 << 20;

fn map_err(path: &Path, message: impl Into<String>) -> CoreError {
    CoreError::MapFile { path: path.to_path_buf(), message: message.into() }
}

/// Reads a whole map file, refusing missing, non-regular, empty and oversized files.
fn read_limited(path: &Path) -> Result<Vec<u8>> {
    read_bounded(path, MAX_MAP_FILE_BYTES, "map file", |m| map_err(path, m))
}

/// Reads a whole file of at most `limit` bytes. Missing files are `NotFound` (naming the
/// `what` and the path); what is not a
/// regular file (a folder, a FIFO that would block, a device such as `/dev/zero` that never
/// ends), empty (or says so: `/proc/kmsg`, a regular file of 0 bytes whose read blocks) or
/// larger than `limit` becomes `bad(reason)`. The reasons name no content of
/// the file.
pub(crate) fn read_bounded(
    path: &Path,
    limit: u64,
    what: &str,
    bad: impl Fn(String) -> CoreError,
) -> Result<Vec<u8>> {
    let io_err = |e: std::io::Error| {
        if e.kind() == std::io::ErrorKind::NotFound {
            CoreError::NotFound { what: format!("{what} {}", path.display()) }
        } else {
            CoreError::Io { path: path.to_path_buf(), source: e }
        }
    };
    let meta = std::fs::metadata(path).map_err(io_err)?;
    if !meta.is_file() {
        let kind = if meta.is_dir() { "a folder" } else { "a special file" };
        return Err(bad(format!("is {kind}, not a regular file")));
    }
    let mib = limit >> 20;
    if meta.len() > limit {
        return Err(bad(format!(
            "file is {} bytes, over the limit of {limit} bytes ({mib} MiB)",
            meta.len()
        )));
    }
    // Refused before it is opened: an empty file, and a kernel file such as `/proc/kmsg`,
    // which reports 0 bytes and whose read may block forever.
    if meta.len() == 0 {
        return Err(bad("file is empty (0 bytes)".to_owned()));
    }
    let file = std::fs::File::open(path).map_err(io_err)?;
    let mut bytes = Vec::new();
    // `take` guards against a file that grows after the size check.
    file.take(limit + 1).read_to_end(&mut bytes).map_err(io_err)?;
    if u64::try_from(bytes.len()).unwrap_or(u64::MAX) > limit {
        return Err(bad(format!("file grew past the limit of {mib} MiB while being read")));
    }
    if bytes.is_empty() {
        return Err(bad("file is empty".to_owned()));
    }
    Ok(bytes)
}

/// Loads a map file as ground truth at the file's own cell size (the simulator then resamples
/// it to `world.resolution`, see [`GroundTruth::resample`]).
///
/// Images: PGM (P2 or P5, 8 or 16 bit) and PNG (1, 2, 4, 8 or 16-bit grey, grey + alpha,
/// RGB, RGBA, palette), recognised by their content. A pixel's value `v` on 0–255 is its grey,
/// or the mean of R, G and B; 16-bit samples are scaled to 0–255.
///
/// What is checked: a PNG to its end, every chunk's CRC (ancillary chunks such as `tEXt`
/// included), consecutive `IDAT` chunks whose zlib stream is whole (Adler-32 checksum
/// included), ends with the `IDAT` data and inflates to exactly the bytes the image needs, and
/// an empty `IEND` chunk with nothing after it. A PGM's header (magic, width, height, maxval,
/// then exactly one whitespace byte before a binary raster), and every pixel of its raster;
/// bytes after a binary raster or values after an ASCII one are not read (Netpbm allows
/// further images there).
///
/// - `*.yaml` / `*.yml`: a ROS `map_server` map, read as YAML 1.2 (block or flow style,
///   quoted or plain values, comments, `---` / `...`, a byte order mark, CRLF line ends; the
///   first document of the file). Keys `image` (relative to the YAML's folder), `resolution`,
///   `origin: [x, y, yaw]` (yaw must be 0), `negate` (0/1), `occupied_thresh`, `free_thresh`
///   are required, `mode` (`trinary`, `scale`, `raw`) is optional (default `trinary`), other
///   keys, nested or not, are ignored. As in `map_server`, `p = (255 − v) / 255`
///   (`p = v / 255` when negated); `p > occupied_thresh` is occupied, `p < free_thresh` free,
///   anything else unknown (in `scale` mode also every pixel that is not opaque). In `raw`
///   mode `p = v / 100` (after negation), values above 100 unknown. Only free pixels are free
///   ground truth: occupied and unknown pixels (the grey 205 of `map_saver`) are walls, since
///   unknown space is not explorable. The grid gets the YAML's resolution and origin.
/// - `*.json`: a `HouseExpo` floor plan (`verts`, the building's outline as a polygon of
///   `[x, y]` points in metres; `bbox`, `room_num` and `room_category` are checked, not used;
///   other keys are ignored), rasterized at `default_resolution` metres per cell: cells whose
///   centre lies inside the outline are free, all others walls, with a border of wall cells
///   around it; the grid's origin is placed so that cells keep the plan's coordinates. At most
///   10 000 points, coordinates within 10⁶ m.
/// - any other path: a bare image; pixels darker than 128 (of 255) are walls, alpha is
///   ignored. The grid has `default_resolution` metres per pixel and its origin at (0, 0).
///
/// Missing files are [`CoreError::NotFound`]; malformed, empty, oversized (over
/// [`MAX_MAP_FILE_BYTES`] or [`MAX_CELLS`] pixels) or all-wall maps are
/// [`CoreError::MapFile`].
pub fn load_map_file(path: &Path, default_resolution: f64) -> Result<GroundTruth> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    if matches!(ext.as_deref(), Some("yaml" | "yml")) {
        return load_ros_map(path);
    }
    if !(default_resolution.is_finite() && default_resolution > 0.0) {
        return Err(CoreError::config(
            "world.resolution",
            format!("must be a positive number of metres, got {default_resolution}"),
        ));
    }
    if ext.as_deref() == Some("json") {
        return load_house_expo(path, default_resolution);
    }
    let bytes = read_limited(path)?;
    let (w, h, occupied) = decode_image(path, &bytes, &|v, _| v < 128.0)?;
    finish(path, w, h, default_resolution, [0.0, 0.0], occupied)
}

fn finish(
    path: &Path,
    w: usize,
    h: usize,
    resolution: f64,
    origin: [f64; 2],
    occupied: Vec<bool>,
) -> Result<GroundTruth> {
    if occupied.iter().all(|&o| o) {
        return Err(map_err(
            path,
            "no free cell: every pixel is a wall or unknown (check negate and the thresholds)",
        ));
    }
    // The grid's checks (origin, size) are about this file, not a scenario field.
    let spec = GridSpec::new(w, h, resolution, origin).map_err(|e| match e {
        CoreError::Config { field, message } => {
            map_err(path, format!("{}: {message}", field.trim_start_matches("world.")))
        }
        other => other,
    })?;
    GroundTruth::new(spec, occupied)
}

// ---------------------------------------------------------------------------------------------
// ROS YAML

/// Most nodes a map YAML may hold, every expansion of an alias (`*name`) counted again: a ROS
/// map YAML has about fifteen. With [`MAX_MAP_FILE_BYTES`] this bounds the work of reading
/// one: the scanner reads each byte once, and the parse stops at the first node past this cap,
/// so an alias bomb (`a: &a [x, x]`, `b: &b [*a, *a]`, … doubling at each line) is refused
/// after [`MAX_YAML_NODES`] nodes instead of growing without end.
const MAX_YAML_NODES: usize = 10_000;

/// Deepest nesting of lists and mappings in a map YAML (ROS maps nest one level); the
/// parser's state is an explicit stack (it has its own limit on flow nesting, too), so deep
/// input cannot overflow the call stack.
const MAX_YAML_DEPTH: usize = 32;

/// Metres per pixel a ROS YAML's `resolution` may have: from 0.1 mm (finer than any mapping
/// lidar resolves) to 100 m (a pixel the size of a city block); the range of
/// `world.map_resolution` for bare images. Outside it a map is a mistake: `1e300` would be
/// resampled to an absurd grid, `1e-300` to a single cell.
const YAML_RESOLUTION: std::ops::RangeInclusive<f64> = 1e-4..=100.0;

/// Longest excerpt of a value from a file that an error shows (in characters); see
/// [`short`].
const MAX_SHOWN_CHARS: usize = 60;

/// A value given by a file, cut to [`MAX_SHOWN_CHARS`] characters with control characters
/// escaped, for the few errors that must show one (the name of a missing image).
fn short(value: &str) -> String {
    let mut out: String =
        value.chars().take(MAX_SHOWN_CHARS).flat_map(char::escape_default).collect();
    if value.chars().nth(MAX_SHOWN_CHARS).is_some() {
        out.push('…');
    }
    out
}

/// A node of a YAML document.
#[derive(Debug, Clone, PartialEq)]
enum Yaml {
    /// A scalar; `plain` when written without quotes (only a plain scalar can be null).
    Scalar {
        text: String,
        plain: bool,
    },
    Seq(Vec<Yaml>),
    Map(Vec<(Yaml, Yaml)>),
}

impl Yaml {
    /// Whether the node is YAML's null: an empty plain scalar, `~` or `null`.
    fn is_null(&self) -> bool {
        matches!(self, Yaml::Scalar { text, plain: true }
            if matches!(text.as_str(), "" | "~" | "null" | "Null" | "NULL"))
    }
}

/// A syntax error of the YAML parser, as its position and the parser's own description (which
/// names the construct expected, never the text found; the one description that quotes a
/// character is cut before it).
fn yaml_syntax(e: &yaml_rust2::ScanError) -> String {
    let info = e.info();
    let info = if info.starts_with("unexpected character") { "unexpected character" } else { info };
    let at = e.marker();
    format!("YAML syntax error at line {}, column {}: {info}", at.line(), at.col() + 1)
}

/// A list or mapping being read.
enum Open {
    Seq { items: Vec<Yaml>, anchor: usize, first: usize },
    Map { entries: Vec<(Yaml, Yaml)>, key: Option<Yaml>, anchor: usize, first: usize },
}

/// Parses the first document of a YAML stream (YAML 1.2, as `map_server` reads its maps:
/// block and flow collections, quoting, comments, `---` / `...`, anchors and aliases, a byte
/// order mark, CRLF line ends) into a tree of at most [`MAX_YAML_NODES`] nodes nested at most
/// [`MAX_YAML_DEPTH`] deep. `None` for a stream without a document (only comments).
fn parse_yaml(text: &str) -> std::result::Result<Option<Yaml>, String> {
    use yaml_rust2::parser::{Event, Parser};
    use yaml_rust2::scanner::TScalarStyle;
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut parser = Parser::new_from_str(text);
    let mut stack: Vec<Open> = Vec::new();
    // Anchored nodes with their sizes in nodes, for aliases.
    let mut anchors: HashMap<usize, (Yaml, usize)> = HashMap::new();
    let mut nodes = 0usize;
    // Counts `n` more nodes; the count so far.
    let count = |nodes: &mut usize, n: usize| {
        *nodes = nodes.saturating_add(n);
        if *nodes > MAX_YAML_NODES {
            Err(format!(
                "more than {MAX_YAML_NODES} YAML nodes (aliases counted at each use): not a \
                 map description"
            ))
        } else {
            Ok(*nodes)
        }
    };
    let deeper = |stack: &Vec<Open>| {
        if stack.len() >= MAX_YAML_DEPTH {
            Err(format!("lists and mappings nested more than {MAX_YAML_DEPTH} deep"))
        } else {
            Ok(())
        }
    };
    loop {
        let (event, _) = parser.next_token().map_err(|e| yaml_syntax(&e))?;
        let (node, anchor, size) = match event {
            Event::StreamEnd | Event::DocumentEnd => return Ok(None),
            Event::Scalar(text, style, anchor, _) => {
                count(&mut nodes, 1)?;
                (Yaml::Scalar { text, plain: style == TScalarStyle::Plain }, anchor, 1)
            }
            Event::SequenceStart(anchor, _) => {
                deeper(&stack)?;
                let first = count(&mut nodes, 1)?;
                stack.push(Open::Seq { items: Vec::new(), anchor, first });
                continue;
            }
            Event::MappingStart(anchor, _) => {
                deeper(&stack)?;
                let first = count(&mut nodes, 1)?;
                stack.push(Open::Map { entries: Vec::new(), key: None, anchor, first });
                continue;
            }
            Event::SequenceEnd | Event::MappingEnd => match stack.pop() {
                Some(Open::Seq { items, anchor, first }) => {
                    (Yaml::Seq(items), anchor, nodes + 1 - first)
                }
                Some(Open::Map { entries, anchor, first, .. }) => {
                    (Yaml::Map(entries), anchor, nodes + 1 - first)
                }
                None => return Err("YAML syntax error: unbalanced list or mapping".to_owned()),
            },
            Event::Alias(id) => {
                let (node, size) = anchors
                    .get(&id)
                    .ok_or_else(|| "YAML alias to an anchor not defined before it".to_owned())?;
                count(&mut nodes, *size)?;
                (node.clone(), 0, *size)
            }
            Event::Nothing | Event::StreamStart | Event::DocumentStart => continue,
        };
        if anchor != 0 {
            anchors.insert(anchor, (node.clone(), size));
        }
        match stack.last_mut() {
            None => return Ok(Some(node)),
            Some(Open::Seq { items, .. }) => items.push(node),
            Some(Open::Map { entries, key, .. }) => match key.take() {
                None => *key = Some(node),
                Some(k) => entries.push((k, node)),
            },
        }
    }
}

/// How `map_server` turns a pixel into occupancy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    Trinary,
    Scale,
    Raw,
}

struct RosMap {
    image: PathBuf,
    /// The `image` value as written, for errors (cut by [`short`] before it is shown).
    image_key: String,
    resolution: f64,
    origin: [f64; 2],
    negate: bool,
    free_thresh: f64,
    mode: Mode,
}

/// The keys of a ROS map YAML that are read; any other key is ignored, as `map_server` does.
const ROS_KEYS: [&str; 7] =
    ["image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode"];

/// Reads a ROS `map_server` YAML. Errors name the key and the problem and never quote the
/// file's text (the YAML may be a link to a file that is not a map).
fn parse_ros_yaml(path: &Path, text: &str) -> Result<RosMap> {
    let err = |m: String| map_err(path, m);
    let root = parse_yaml(text).map_err(err)?;
    let Some(Yaml::Map(entries)) = root else {
        let what = match root {
            None => "no YAML document",
            Some(Yaml::Seq(_)) => "a YAML list",
            Some(_) => "a single YAML value",
        };
        return Err(err(format!(
            "holds {what}, not a mapping of keys (`image: …`, `resolution: …`, …)"
        )));
    };
    let mut doc: HashMap<&str, &Yaml> = HashMap::new();
    for (key, value) in &entries {
        let Yaml::Scalar { text: key, .. } = key else { continue };
        let Some(&known) = ROS_KEYS.iter().find(|k| **k == key.as_str()) else { continue };
        if doc.insert(known, value).is_some() {
            return Err(err(format!("key `{known}` is given twice")));
        }
    }
    // A key's single value; `None` when it is missing or null.
    let scalar = |key: &str| -> Result<Option<&str>> {
        match doc.get(key) {
            None => Ok(None),
            Some(v) if v.is_null() => Ok(None),
            Some(Yaml::Scalar { text, .. }) => Ok(Some(text.as_str())),
            Some(_) => {
                Err(err(format!("key `{key}` must be a single value, not a list or mapping")))
            }
        }
    };
    let required = |key: &str| -> Result<&str> {
        scalar(key)?.ok_or_else(|| err(format!("missing required key `{key}`")))
    };
    let number = |key: &str, s: &str| -> Result<f64> {
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| err(format!("key `{key}` must be a finite number")))
    };
    let image_key = required("image")?;
    if image_key.is_empty() {
        return Err(err("key `image` is empty".into()));
    }
    let resolution = number("resolution", required("resolution")?)?;
    if !YAML_RESOLUTION.contains(&resolution) {
        return Err(err(format!(
            "key `resolution` must be in [{}, {}] metres per pixel, got {}",
            YAML_RESOLUTION.start(),
            YAML_RESOLUTION.end(),
            shown(resolution)
        )));
    }
    let origin = match doc.get("origin") {
        None => return Err(err("missing required key `origin`".into())),
        Some(Yaml::Seq(items)) if (2..=3).contains(&items.len()) => {
            let v: Vec<f64> = items
                .iter()
                .map(|item| match item {
                    Yaml::Scalar { text, .. } => number("origin", text),
                    _ => Err(err("key `origin` must be a list of numbers [x, y, yaw]".into())),
                })
                .collect::<Result<_>>()?;
            if !v[..2].iter().all(|c| c.abs() <= MAX_ORIGIN) {
                return Err(err(format!(
                    "key `origin`: x and y must be at most {MAX_ORIGIN:e} m from 0, got [{}, {}]",
                    shown(v[0]),
                    shown(v[1])
                )));
            }
            if v.len() == 3 && v[2].abs() > 1e-12 {
                return Err(err(format!(
                    "key `origin`: yaw {} is not supported: rotated maps must have yaw 0",
                    shown(v[2])
                )));
            }
            [v[0], v[1]]
        }
        Some(Yaml::Seq(items)) => {
            return Err(err(format!(
                "key `origin` must be a list [x, y, yaw], got {} items",
                items.len()
            )))
        }
        Some(_) => return Err(err("key `origin` must be a list [x, y, yaw]".into())),
    };
    let negate = match required("negate")?.to_ascii_lowercase().as_str() {
        "0" | "false" => false,
        "1" | "true" => true,
        _ => return Err(err("key `negate` must be 0 or 1".into())),
    };
    let occupied_thresh = number("occupied_thresh", required("occupied_thresh")?)?;
    let free_thresh = number("free_thresh", required("free_thresh")?)?;
    if !(0.0..=1.0).contains(&free_thresh)
        || !(0.0..=1.0).contains(&occupied_thresh)
        || free_thresh > occupied_thresh
    {
        return Err(err(format!(
            "thresholds must satisfy 0 ≤ free_thresh ≤ occupied_thresh ≤ 1, got free_thresh = \
             {}, occupied_thresh = {}",
            shown(free_thresh),
            shown(occupied_thresh)
        )));
    }
    let mode = match scalar("mode")? {
        None | Some("trinary") => Mode::Trinary,
        Some("scale") => Mode::Scale,
        Some("raw") => Mode::Raw,
        Some(_) => return Err(err("key `mode` must be trinary, scale or raw".into())),
    };
    let image = contained_image_path(path, Path::new(image_key)).map_err(err)?;
    Ok(RosMap {
        image,
        image_key: image_key.to_owned(),
        resolution,
        origin,
        negate,
        free_thresh,
        mode,
    })
}

/// The image a YAML names, which must lie in the YAML's folder or below it: a map file is data
/// someone else wrote, and `image: /etc/shadow` or `../../secret` must not make the loader
/// read (and describe) a file outside the folder the user pointed at. Symbolic links are
/// followed before the check, so a link out of the folder is refused as well.
fn contained_image_path(yaml: &Path, image: &Path) -> std::result::Result<PathBuf, String> {
    use std::path::Component;
    // The messages do not show the value: it is text of the file.
    if image.is_absolute() || image.components().any(|c| matches!(c, Component::Prefix(_))) {
        return Err("key `image` is an absolute path; it must be relative to the YAML's folder \
                    (copy the image next to the YAML)"
            .to_owned());
    }
    if image.components().any(|c| c == Component::ParentDir) {
        return Err("key `image` leaves the YAML's folder (`..`); the image must be in that \
                    folder or below it"
            .to_owned());
    }
    let folder = yaml.parent().unwrap_or(Path::new(""));
    let joined = folder.join(image);
    // A missing image is reported by the read that follows, as a missing file.
    if resolves_outside(folder, &joined) {
        return Err("key `image` is a link to a file outside the YAML's folder; the image must \
                    be in that folder or below it"
            .to_owned());
    }
    Ok(joined)
}

/// Whether `path`, its symbolic links followed, lies outside `folder` (its links followed
/// too): the containment rule of map files, for a ROS YAML's image and a dataset folder's
/// entries. `false` when either cannot be resolved (a missing file is reported by the read
/// that follows). Hard links cannot be told from the file itself and are not detected.
pub(crate) fn resolves_outside(folder: &Path, path: &Path) -> bool {
    let folder = if folder.as_os_str().is_empty() { Path::new(".") } else { folder };
    match (std::fs::canonicalize(folder), std::fs::canonicalize(path)) {
        (Ok(real_folder), Ok(real_path)) => !real_path.starts_with(real_folder),
        _ => false,
    }
}

/// The image a ROS `map_server` YAML names, resolved against the YAML's folder.
pub(crate) fn ros_image_path(path: &Path) -> Result<PathBuf> {
    let bytes = read_limited(path)?;
    let text = std::str::from_utf8(&bytes).map_err(|_| map_err(path, "not UTF-8 text"))?;
    Ok(parse_ros_yaml(path, text)?.image)
}

fn load_ros_map(path: &Path) -> Result<GroundTruth> {
    let bytes = read_limited(path)?;
    let text = std::str::from_utf8(&bytes).map_err(|_| map_err(path, "not UTF-8 text"))?;
    let map = parse_ros_yaml(path, text)?;
    let image = read_limited(&map.image).map_err(|e| match e {
        CoreError::NotFound { .. } => CoreError::NotFound {
            what: format!(
                "image `{}` named by key `image` of map file {}",
                short(&map.image_key),
                path.display()
            ),
        },
        other => other,
    })?;
    let RosMap { negate, free_thresh, mode, .. } = map;
    // Wall unless free: occupied and unknown (between the thresholds) are both walls, so
    // `occupied_thresh` changes nothing for a boolean ground truth. In `scale` mode a pixel
    // that is not opaque is unknown, as in map_server.
    let classify = move |v: f64, opaque: bool| {
        if mode == Mode::Scale && !opaque {
            return true;
        }
        let v = if negate { 255.0 - v } else { v };
        let p = match mode {
            Mode::Trinary | Mode::Scale => (255.0 - v) / 255.0,
            Mode::Raw if v > 100.0 => return true,
            Mode::Raw => v / 100.0,
        };
        p >= free_thresh
    };
    let (w, h, occupied) = decode_image(&map.image, &image, &classify)?;
    finish(&map.image, w, h, map.resolution, map.origin, occupied)
}

// ---------------------------------------------------------------------------------------------
// Images

const PNG_SIGNATURE: &[u8] = b"\x89PNG\r\n\x1a\n";

/// Decodes a PGM or PNG into `(width, height, occupied)` in grid order (`iy` up);
/// `is_wall` gets each pixel's grey value on a 0–255 scale and whether it is opaque (alpha at
/// its maximum; images without alpha are opaque).
fn decode_image(
    path: &Path,
    bytes: &[u8],
    is_wall: &dyn Fn(f64, bool) -> bool,
) -> Result<(usize, usize, Vec<bool>)> {
    if bytes.starts_with(PNG_SIGNATURE) {
        return decode_png(path, bytes, is_wall);
    }
    match bytes {
        [b'P', b'2' | b'5', ..] => decode_pgm(path, bytes, is_wall),
        [b'P', d @ b'1'..=b'7', ..] => Err(map_err(
            path,
            format!(
                "unsupported Netpbm type P{}: only greyscale PGM (P2, P5) is supported",
                char::from(*d)
            ),
        )),
        // No bytes of the file in the message: the path may name a file that is not a map.
        _ => Err(map_err(path, "not a PGM (P2/P5) or PNG image")),
    }
}

/// Checks image dimensions before anything is allocated.
fn check_size(path: &Path, w: usize, h: usize) -> Result<usize> {
    if w == 0 || h == 0 {
        return Err(map_err(path, format!("zero-size image ({w}×{h} pixels)")));
    }
    match w.checked_mul(h) {
        Some(n) if n <= MAX_CELLS => Ok(n),
        _ => Err(map_err(
            path,
            format!("image of {w}×{h} pixels exceeds the limit of {MAX_CELLS} pixels"),
        )),
    }
}

/// A per-value lookup for 8-bit samples (and any `maxval`), so the classifier runs once per
/// possible value, not once per pixel.
fn lookup(maxval: u32, opaque: bool, is_wall: &dyn Fn(f64, bool) -> bool) -> Vec<bool> {
    (0..=maxval).map(|v| is_wall(f64::from(v) * 255.0 / f64::from(maxval), opaque)).collect()
}

/// Reads header tokens of a PGM, skipping whitespace and `#` comments.
struct PgmHeader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> PgmHeader<'a> {
    fn skip_space(&mut self) {
        while let Some(&c) = self.bytes.get(self.pos) {
            if c == b'#' {
                while self.bytes.get(self.pos).is_some_and(|&c| c != b'\n' && c != b'\r') {
                    self.pos += 1;
                }
            } else if c.is_ascii_whitespace() {
                self.pos += 1;
            } else {
                break;
            }
        }
    }

    fn token(&mut self) -> Option<&'a [u8]> {
        self.skip_space();
        let start = self.pos;
        while self.bytes.get(self.pos).is_some_and(|c| !c.is_ascii_whitespace() && *c != b'#') {
            self.pos += 1;
        }
        (self.pos > start).then(|| &self.bytes[start..self.pos])
    }
}

/// Why a PGM token is not a number, without quoting it (the file may not be an image).
fn not_a_number(tok: &[u8]) -> String {
    if tok.iter().all(u8::is_ascii_digit) {
        format!("a number of {} digits, too large", tok.len())
    } else {
        "not a decimal number".to_owned()
    }
}

fn decode_pgm(
    path: &Path,
    bytes: &[u8],
    is_wall: &dyn Fn(f64, bool) -> bool,
) -> Result<(usize, usize, Vec<bool>)> {
    let ascii = bytes[1] == b'2';
    let mut hdr = PgmHeader { bytes, pos: 2 };
    if !hdr.bytes.get(2).is_some_and(|c| c.is_ascii_whitespace() || *c == b'#') {
        return Err(map_err(path, "bad magic: expected whitespace after P2/P5"));
    }
    let mut field = |name: &str| -> Result<usize> {
        let tok = hdr
            .token()
            .ok_or_else(|| map_err(path, format!("PGM header ends before the {name}")))?;
        std::str::from_utf8(tok).ok().and_then(|t| t.parse::<usize>().ok()).ok_or_else(|| {
            map_err(path, format!("PGM header: the {name} is {}", not_a_number(tok)))
        })
    };
    let w = field("width")?;
    let h = field("height")?;
    let maxval = field("maxval")?;
    let n = check_size(path, w, h)?;
    let maxval = u16::try_from(maxval)
        .ok()
        .filter(|&m| m > 0)
        .ok_or_else(|| map_err(path, format!("PGM maxval must be in 1..=65535, got {maxval}")))?;
    let table = lookup(u32::from(maxval), true, is_wall);
    let mut occupied = vec![true; n];
    let mut put = |i: usize, v: u32| -> Result<()> {
        let Some(&wall) = table.get(usize::try_from(v).unwrap_or(usize::MAX)) else {
            return Err(map_err(path, format!("pixel value {v} exceeds maxval {maxval}")));
        };
        let (row, ix) = (i / w, i % w);
        occupied[(h - 1 - row) * w + ix] = wall;
        Ok(())
    };
    if ascii {
        let mut count = 0;
        while let Some(tok) = hdr.token() {
            if count == n {
                break;
            }
            let v = std::str::from_utf8(tok).ok().and_then(|t| t.parse::<u32>().ok());
            let v = v.ok_or_else(|| {
                map_err(path, format!("pixel {count} of the raster is {}", not_a_number(tok)))
            })?;
            put(count, v)?;
            count += 1;
        }
        if count < n {
            return Err(map_err(
                path,
                format!("truncated pixel data: expected {w}×{h} = {n} values, found {count}"),
            ));
        }
    } else {
        // Exactly one whitespace byte separates maxval from the raster. A comment there
        // (`255#x`) would leave the raster's start ambiguous (readers disagree), so it is
        // refused rather than read as pixels.
        if !bytes.get(hdr.pos).is_some_and(u8::is_ascii_whitespace) {
            return Err(map_err(
                path,
                "PGM header: the maxval must be followed by one whitespace byte, then the raster \
                 (no comment between them)",
            ));
        }
        let start = hdr.pos + 1;
        let bpp = if maxval > 255 { 2 } else { 1 };
        let need = n * bpp;
        let data = bytes.get(start..).unwrap_or(&[]);
        if data.len() < need {
            return Err(map_err(
                path,
                format!(
                    "truncated pixel data: expected {need} bytes for {w}×{h} pixels, found {}",
                    data.len()
                ),
            ));
        }
        if bpp == 1 {
            for (i, &v) in data[..need].iter().enumerate() {
                put(i, u32::from(v))?;
            }
        } else {
            for (i, v) in data[..need].chunks_exact(2).enumerate() {
                put(i, u32::from(u16::from_be_bytes([v[0], v[1]])))?;
            }
        }
    }
    Ok((w, h, occupied))
}

/// Bytes of the zlib-compressed pixel data a PNG needs: a filter byte and the packed samples
/// of each row, of each Adam7 pass when interlaced (passes of no pixel have no rows).
fn png_raw_bytes(info: &png::Info<'_>) -> u64 {
    // Adam7: (first column, column step, first row, row step) of each pass.
    const PASSES: [(u64, u64, u64, u64); 7] = [
        (0, 8, 0, 8),
        (4, 8, 0, 8),
        (0, 4, 4, 8),
        (2, 4, 0, 4),
        (0, 2, 2, 4),
        (1, 2, 0, 2),
        (0, 1, 1, 2),
    ];
    let bits = u64::try_from(info.color_type.samples()).unwrap_or(u64::MAX)
        * u64::from(info.bit_depth as u8);
    let (w, h) = (u64::from(info.width), u64::from(info.height));
    let rows =
        // Saturating: the sizes are checked against MAX_CELLS afterwards.
        |pw: u64, ph: u64| {
            if pw == 0 || ph == 0 {
                0
            } else {
                ph.saturating_mul(pw.saturating_mul(bits).div_ceil(8).saturating_add(1))
            }
        };
    if !info.interlaced {
        return rows(w, h);
    }
    PASSES
        .iter()
        .map(|&(x0, dx, y0, dy)| {
            rows(w.saturating_sub(x0).div_ceil(dx), h.saturating_sub(y0).div_ceil(dy))
        })
        .sum()
}

/// Checks a PNG to its end, what the decoder does not: every chunk's CRC (the decoder skips
/// ancillary chunks such as `tEXt` whose CRC is wrong), the chunk sequence up to an empty `IEND`
/// chunk with nothing after it (the decoder stops reading at `IEND`), consecutive `IDAT`
/// chunks, and their zlib stream: valid, Adler-32 checksum included (the decoder skips it by
/// default), no data after its end, and exactly `raw_bytes` bytes once inflated (the decoder
/// stops once it has the pixels it needs). The messages name chunk types, never data.
fn check_png_structure(bytes: &[u8], raw_bytes: u64) -> std::result::Result<(), String> {
    let mut pos = PNG_SIGNATURE.len();
    let mut idat: Vec<&[u8]> = Vec::new();
    let mut after_idat = false;
    loop {
        let Some(head) = bytes.get(pos..pos.saturating_add(8)) else {
            return Err("the file ends before its IEND chunk (cut short?)".to_owned());
        };
        let len = u32::from_be_bytes([head[0], head[1], head[2], head[3]]);
        let kind = [head[4], head[5], head[6], head[7]];
        if !kind.iter().all(u8::is_ascii_alphabetic) {
            return Err(format!("the chunk at byte {pos} has a type that is not four letters"));
        }
        // Four ASCII letters: valid UTF-8.
        let name = std::str::from_utf8(&kind).unwrap_or("?");
        if len > 0x7fff_ffff {
            return Err(format!("{name} chunk length is over 2^31 - 1 bytes"));
        }
        let data_start = pos + 8;
        let data_end = data_start.saturating_add(usize::try_from(len).unwrap_or(usize::MAX));
        let (Some(data), Some(crc)) =
            (bytes.get(data_start..data_end), bytes.get(data_end..data_end.saturating_add(4)))
        else {
            return Err(format!("the file ends inside its {name} chunk (cut short?)"));
        };
        if crc32fast::hash(&bytes[pos + 4..data_end])
            != u32::from_be_bytes([crc[0], crc[1], crc[2], crc[3]])
        {
            return Err(format!("the CRC of its {name} chunk (at byte {pos}) is wrong"));
        }
        if &kind == b"IDAT" {
            if after_idat {
                return Err("its IDAT chunks are not consecutive".to_owned());
            }
            idat.push(data);
        } else if !idat.is_empty() {
            after_idat = true;
        }
        pos = data_end + 4;
        if &kind == b"IEND" {
            if len != 0 {
                return Err("its IEND chunk is not empty".to_owned());
            }
            if pos != bytes.len() {
                return Err(format!("{} bytes follow its IEND chunk", bytes.len() - pos));
            }
            break;
        }
    }
    check_png_zlib(&idat, raw_bytes)
}

/// Inflates the `IDAT` data in a fixed window (nothing of the image's size is allocated) and
/// checks it: a complete zlib stream with the right Adler-32, nothing after it, `raw_bytes`
/// bytes. The work stops as soon as the output passes `raw_bytes`.
fn check_png_zlib(parts: &[&[u8]], raw_bytes: u64) -> std::result::Result<(), String> {
    // The deflate window is 32 KiB: the decompressor may refer back that far.
    const WINDOW: usize = 32 << 10;
    if parts.is_empty() {
        return Err("it has no IDAT chunk".to_owned());
    }
    let mut inflate = fdeflate::Decompressor::new();
    let mut out = vec![0u8; 4 * WINDOW];
    let (mut at, mut total) = (0usize, 0u64);
    for (i, part) in parts.iter().enumerate() {
        let mut input = *part;
        let last = i + 1 == parts.len();
        loop {
            if inflate.is_done() {
                if !input.is_empty() || parts[i + 1..].iter().any(|p| !p.is_empty()) {
                    return Err("its IDAT data goes on after the end of the zlib stream".to_owned());
                }
                break;
            }
            if at == out.len() {
                out.copy_within(at - WINDOW.., 0);
                at = WINDOW;
            }
            let (used, made) = inflate
                .read(input, &mut out, at, last)
                .map_err(|e| format!("its IDAT data is not a valid zlib stream ({e:?})"))?;
            input = &input[used..];
            at += made;
            total = total.saturating_add(u64::try_from(made).unwrap_or(u64::MAX));
            if total > raw_bytes {
                return Err(format!(
                    "its IDAT data inflates to more than the {raw_bytes} bytes the image needs"
                ));
            }
            if input.is_empty() && made == 0 && !inflate.is_done() {
                break;
            }
        }
    }
    if !inflate.is_done() {
        return Err("the zlib stream of its IDAT data is cut short".to_owned());
    }
    if total != raw_bytes {
        return Err(format!(
            "its IDAT data inflates to {total} bytes, the image needs {raw_bytes}"
        ));
    }
    Ok(())
}

fn decode_png(
    path: &Path,
    bytes: &[u8],
    is_wall: &dyn Fn(f64, bool) -> bool,
) -> Result<(usize, usize, Vec<bool>)> {
    let bad = |e: png::DecodingError| map_err(path, format!("invalid or truncated PNG: {e}"));
    let mut decoder = png::Decoder::new(Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let header = decoder.read_header_info().map_err(bad)?;
    let (w, h) = header.size();
    let raw_bytes = png_raw_bytes(header);
    let w = usize::try_from(w).unwrap_or(usize::MAX);
    let h = usize::try_from(h).unwrap_or(usize::MAX);
    let n = check_size(path, w, h)?;
    check_png_structure(bytes, raw_bytes)
        .map_err(|m| map_err(path, format!("invalid PNG: {m}")))?;
    let mut reader = decoder.read_info().map_err(bad)?;
    let (color, depth) = reader.output_color_type();
    if depth != png::BitDepth::Eight {
        return Err(map_err(path, format!("unsupported PNG bit depth {depth:?} after expansion")));
    }
    let channels = color.samples();
    let table = lookup(255, true, is_wall);
    let see_through = lookup(255, false, is_wall);
    let alpha = matches!(channels, 2 | 4);
    let mut occupied = vec![true; n];
    let mut put_row = |row: usize, data: &[u8]| -> Result<()> {
        if data.len() < w * channels {
            return Err(map_err(path, "truncated PNG row"));
        }
        let out = &mut occupied[(h - 1 - row) * w..(h - row) * w];
        for (o, px) in out.iter_mut().zip(data.chunks_exact(channels)) {
            // Grey (+ alpha) or the mean of R, G, B (+ alpha), like map_server.
            let v = if channels >= 3 {
                (u16::from(px[0]) + u16::from(px[1]) + u16::from(px[2])) / 3
            } else {
                u16::from(px[0])
            };
            let transparent = alpha && px[channels - 1] < u8::MAX;
            *o = if transparent { see_through[usize::from(v)] } else { table[usize::from(v)] };
        }
        Ok(())
    };
    if reader.info().interlaced {
        let size = reader
            .output_buffer_size()
            .ok_or_else(|| map_err(path, "PNG output buffer does not fit in memory"))?;
        let mut buf = vec![0; size];
        let info = reader.next_frame(&mut buf).map_err(bad)?;
        for row in 0..h {
            put_row(row, &buf[row * info.line_size..(row + 1) * info.line_size])?;
        }
    } else {
        for row in 0..h {
            let data = reader
                .next_row()
                .map_err(bad)?
                .ok_or_else(|| map_err(path, format!("truncated PNG: {row} of {h} rows")))?;
            put_row(row, data.data())?;
        }
    }
    // The rest of the file: the CRC of the last image chunk and the IEND chunk. A file cut
    // short or damaged after its pixels is as broken as one damaged before them.
    reader.finish().map_err(bad)?;
    Ok((w, h, occupied))
}

// ---------------------------------------------------------------------------------------------
// HouseExpo floor plans

/// Most outline vertices a `HouseExpo` plan may have (the data set's plans have tens to a few
/// hundred): with [`MAX_CELLS`], this bounds the rasterization (one pass over the edges per
/// row of cells).
const MAX_PLAN_VERTICES: usize = 10_000;

/// Largest coordinate of a floor plan, in metres from 0.
const MAX_PLAN_COORD: f64 = 1e6;

/// Wall cells around a rasterized floor plan's outline box.
const PLAN_BORDER_CELLS: usize = 2;

/// A `HouseExpo` floor plan (`verts`, `bbox`, `room_num`, `room_category`; other keys ignored).
#[derive(serde::Deserialize)]
struct HouseExpoPlan {
    verts: Vec<[f64; 2]>,
    bbox: Option<PlanBox>,
    room_num: Option<u32>,
    room_category: Option<HashMap<String, Vec<[f64; 4]>>>,
}

#[derive(serde::Deserialize)]
struct PlanBox {
    min: [f64; 2],
    max: [f64; 2],
}

/// The key path of a JSON error (`verts[3][0]`, `room_category.kitchen[0]`), cut by
/// [`short`]; `the document` at the top.
fn json_key(path: &serde_path_to_error::Path) -> String {
    let p = path.to_string();
    if p == "." || p.is_empty() {
        "the document".to_owned()
    } else {
        format!("key `{}`", short(&p))
    }
}

/// Reads a `HouseExpo` JSON floor plan; the errors name the key and the problem, never the
/// file's text (serde's own messages quote the values they reject, so they are not shown).
fn parse_house_expo(path: &Path, bytes: &[u8]) -> Result<HouseExpoPlan> {
    let err = |m: String| map_err(path, m);
    // serde would read a list as the plan's fields in order: only an object is a plan.
    if bytes.iter().find(|b| !b.is_ascii_whitespace()) != Some(&b'{') {
        return Err(err("the document must be a JSON object (`{\"verts\": …}`)".to_owned()));
    }
    let mut de = serde_json::Deserializer::from_slice(bytes);
    let plan: HouseExpoPlan = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let at = json_key(e.path());
        let inner = e.inner();
        let text = inner.to_string();
        // serde's message for a missing key names a key of the plan's own (not file text).
        let missing = text
            .strip_prefix("missing field `")
            .and_then(|rest| rest.split('`').next())
            .filter(|k| ["verts", "min", "max"].contains(k));
        if let Some(k) = missing {
            let within = if at == "the document" { String::new() } else { format!(" in {at}") };
            return err(format!("missing required key `{k}`{within}"));
        }
        let what = match inner.classify() {
            serde_json::error::Category::Io | serde_json::error::Category::Eof => {
                "the JSON ends early".to_owned()
            }
            serde_json::error::Category::Syntax => {
                format!("JSON syntax error at line {}, column {}", inner.line(), inner.column())
            }
            serde_json::error::Category::Data => format!(
                "{at} is missing or of the wrong type (line {}, column {}): a HouseExpo plan has \
                 `verts` [[x, y], …], `bbox` {{\"min\": [x, y], \"max\": [x, y]}}, `room_num` \
                 and `room_category` {{name: [[xmin, ymin, xmax, ymax], …]}}",
                inner.line(),
                inner.column()
            ),
        };
        err(what)
    })?;
    de.end().map_err(|_| err("text after the end of the JSON document".to_owned()))?;
    if plan.verts.len() < 3 {
        return Err(err(format!(
            "key `verts` must be a polygon of at least 3 points, got {}",
            plan.verts.len()
        )));
    }
    if plan.verts.len() > MAX_PLAN_VERTICES {
        return Err(err(format!(
            "key `verts` has {} points, over the limit of {MAX_PLAN_VERTICES}",
            plan.verts.len()
        )));
    }
    let coord_ok = |v: &f64| v.is_finite() && v.abs() <= MAX_PLAN_COORD;
    if let Some(i) = plan.verts.iter().position(|p| !p.iter().all(coord_ok)) {
        return Err(err(format!(
            "key `verts[{i}]`: coordinates must be finite and at most {MAX_PLAN_COORD:e} m from 0"
        )));
    }
    if let Some(b) = &plan.bbox {
        let ok = b.min.iter().chain(&b.max).all(coord_ok)
            && b.min[0] <= b.max[0]
            && b.min[1] <= b.max[1];
        if !ok {
            return Err(err("key `bbox` must have finite `min` ≤ `max`".to_owned()));
        }
    }
    for (name, rooms) in plan.room_category.iter().flatten() {
        for (i, r) in rooms.iter().enumerate() {
            if !(r.iter().all(coord_ok) && r[0] <= r[2] && r[1] <= r[3]) {
                return Err(err(format!(
                    "key `room_category.{}[{i}]` must be [xmin, ymin, xmax, ymax] with finite \
                     min ≤ max",
                    short(name)
                )));
            }
        }
    }
    let _ = plan.room_num;
    Ok(plan)
}

/// Rasterizes a floor plan's outline at `resolution` metres per cell: cells whose centre lies
/// inside the polygon (even-odd rule) are free, all others walls, with
/// [`PLAN_BORDER_CELLS`] wall cells around the outline's bounding box. The grid's origin is the
/// corner of that border, in the plan's coordinates.
fn rasterize_plan(path: &Path, plan: &HouseExpoPlan, resolution: f64) -> Result<GroundTruth> {
    let err = |m: String| map_err(path, m);
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &plan.verts {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    if hi[0] - lo[0] < resolution || hi[1] - lo[1] < resolution {
        return Err(err(format!(
            "key `verts`: the outline is less than one cell ({} m) wide or high",
            shown(resolution)
        )));
    }
    // Cells along an axis: the outline's extent in cells, plus the border on both sides.
    let cells = |extent: f64| -> Option<usize> {
        let n = (extent / resolution).ceil();
        // MAX_CELLS is far below 2^53: the comparison is exact, and the cast of a whole,
        // non-negative number at most that large truncates nothing.
        #[allow(
            clippy::cast_precision_loss,
            clippy::cast_possible_truncation,
            clippy::cast_sign_loss
        )]
        let n = (n <= MAX_CELLS as f64).then_some(n as usize)?;
        n.checked_add(2 * PLAN_BORDER_CELLS)
    };
    let (Some(w), Some(h)) = (cells(hi[0] - lo[0]), cells(hi[1] - lo[1])) else {
        return Err(err(format!(
            "key `verts`: the outline exceeds the limit of {MAX_CELLS} cells"
        )));
    };
    check_size(path, w, h)?;
    #[allow(clippy::cast_precision_loss)] // a handful of cells, exact
    let border = PLAN_BORDER_CELLS as f64 * resolution;
    let origin = [lo[0] - border, lo[1] - border];
    let mut occupied = vec![true; w * h];
    let n = plan.verts.len();
    let mut crossings: Vec<f64> = Vec::new();
    for iy in 0..h {
        #[allow(clippy::cast_precision_loss)] // iy < MAX_CELLS, exact in f64
        let y = origin[1] + (iy as f64 + 0.5) * resolution;
        crossings.clear();
        for i in 0..n {
            let (a, b) = (plan.verts[i], plan.verts[(i + 1) % n]);
            // Half-open in y, so a vertex on the row is counted once.
            if (a[1] <= y) != (b[1] <= y) {
                crossings.push(a[0] + (y - a[1]) / (b[1] - a[1]) * (b[0] - a[0]));
            }
        }
        crossings.sort_by(f64::total_cmp);
        let row = &mut occupied[iy * w..(iy + 1) * w];
        for span in crossings.chunks_exact(2) {
            // Cells whose centre x lies in [span[0], span[1]).
            let first = ((span[0] - origin[0]) / resolution - 0.5).ceil().max(0.0);
            let end = ((span[1] - origin[0]) / resolution - 0.5).ceil().max(0.0);
            // Both are whole numbers in [0, w + 1] (the outline lies inside the grid).
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let (first, end) = ((first as usize).min(w), (end as usize).min(w));
            for cell in row.iter_mut().take(end).skip(first) {
                *cell = false;
            }
        }
    }
    finish(path, w, h, resolution, origin, occupied)
}

/// Loads a `HouseExpo` JSON floor plan at `resolution` metres per cell (see [`load_map_file`]).
fn load_house_expo(path: &Path, resolution: f64) -> Result<GroundTruth> {
    let bytes = read_limited(path)?;
    let plan = parse_house_expo(path, &bytes)?;
    rasterize_plan(path, &plan, resolution)
}

// ---------------------------------------------------------------------------------------------
// Export

/// Grey value of free cells in exported images (as `map_saver` writes them).
const FREE_GREY: u8 = 254;

fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    std::fs::write(path, bytes).map_err(|source| CoreError::Io { path: path.to_path_buf(), source })
}

fn pgm_bytes(gt: &GroundTruth) -> Vec<u8> {
    let spec = gt.spec();
    let (w, h) = (spec.width(), spec.height());
    let mut out = format!("P5\n# frontier-gym ground truth\n{w} {h}\n255\n").into_bytes();
    out.reserve(w * h);
    for row in 0..h {
        let iy = h - 1 - row;
        out.extend(
            gt.occupied()[iy * w..(iy + 1) * w].iter().map(|&o| if o { 0 } else { FREE_GREY }),
        );
    }
    out
}

/// Writes the ground truth as a binary 8-bit PGM, top row first: walls 0, free 254.
pub fn save_pgm(gt: &GroundTruth, path: &Path) -> Result<()> {
    write_file(path, &pgm_bytes(gt))
}

/// Writes a ROS `map_server` map: the YAML at `yaml_path` and the image next to it with the
/// same name and extension `.pgm` (trinary, thresholds 0.65 / 0.196, resolution and origin
/// from the grid). [`load_map_file`] on the YAML gives back the same ground truth.
pub fn save_ros_map(gt: &GroundTruth, yaml_path: &Path) -> Result<()> {
    let image = yaml_path.with_extension("pgm");
    if image == yaml_path {
        return Err(map_err(yaml_path, "the YAML path must not end in .pgm"));
    }
    let name = image
        .file_name()
        .and_then(|n| n.to_str())
        .ok_or_else(|| map_err(yaml_path, "the file name is not valid UTF-8"))?;
    let spec = gt.spec();
    let [ox, oy] = spec.origin();
    // `{}` prints the shortest decimal that parses back to the same f64.
    let yaml = format!(
        "# frontier-gym ground truth\nimage: '{}'\nresolution: {}\norigin: [{ox}, {oy}, 0.0]\n\
         negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n",
        name.replace('\'', "''"),
        spec.resolution()
    );
    write_file(&image, &pgm_bytes(gt))?;
    write_file(yaml_path, yaml.as_bytes())
}

#[cfg(test)]
#[allow(clippy::float_cmp)] // resolutions and origins must round-trip exactly
mod tests {
    use super::*;

    /// A fresh directory per test (tests run in parallel).
    fn tmp(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("frontier_gym_world_{}_{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn message(e: &CoreError) -> &str {
        match e {
            CoreError::MapFile { message, .. } => message,
            other => panic!("expected a MapFile error, got {other:?}"),
        }
    }

    fn load_err(dir: &Path, name: &str, bytes: &[u8]) -> String {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        message(&load_map_file(&p, 0.1).unwrap_err()).to_string()
    }

    /// 4 × 3 with an L-shaped wall in the top-left and one wall cell at the bottom right.
    fn asymmetric() -> GroundTruth {
        let spec = GridSpec::new(4, 3, 0.05, [-1.5, 2.25]).unwrap();
        let mut gt = GroundTruth::filled(spec, false);
        gt.set_occupied(0, 2, true);
        gt.set_occupied(1, 2, true);
        gt.set_occupied(0, 1, true);
        gt.set_occupied(3, 0, true);
        gt
    }

    #[test]
    fn ros_map_round_trips_with_the_y_flip() {
        let dir = tmp("roundtrip");
        let gt = asymmetric();
        let yaml = dir.join("office.yaml");
        save_ros_map(&gt, &yaml).unwrap();
        let back = load_map_file(&yaml, 99.0).unwrap();
        assert_eq!(back, gt);
        assert!(back.is_occupied(0, 2) && back.is_occupied(0, 1) && back.is_occupied(3, 0));
        assert!(!back.is_occupied(3, 2) && !back.is_occupied(0, 0));
        // The image's first row is the top of the map.
        let pgm = std::fs::read(dir.join("office.pgm")).unwrap();
        let raster = &pgm[pgm.len() - 12..];
        assert_eq!(raster, [0, 0, 254, 254, 0, 254, 254, 254, 254, 254, 254, 0]);
        // The bare image loads at the caller's resolution with the origin at 0.
        let bare = load_map_file(&dir.join("office.pgm"), 0.05).unwrap();
        assert_eq!(bare.occupied(), gt.occupied());
        assert_eq!(bare.spec().origin(), [0.0, 0.0]);
        save_pgm(&gt, &dir.join("plain.pgm")).unwrap();
        assert_eq!(std::fs::read(dir.join("plain.pgm")).unwrap(), pgm);
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn generated_world_round_trips() {
        let dir = tmp("generated");
        let spec = GridSpec::new(120, 90, 0.1, [3.0, -4.5]).unwrap();
        let gt = crate::world::rooms(spec, &crate::world::RoomsParams::default(), 4).unwrap();
        save_ros_map(&gt, &dir.join("w.yml")).unwrap();
        assert_eq!(load_map_file(&dir.join("w.yml"), 1.0).unwrap(), gt);
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn pgm_ascii_binary_and_16_bit() {
        let dir = tmp("pgm");
        // Top row: wall, free, free; bottom row: free, free, wall (iy up).
        let p2 = b"P2\n# a comment\n3 2 # trailing\n255\n0 255 200\n# mid\n130 255 127\n";
        let p = dir.join("a.pgm");
        std::fs::write(&p, p2).unwrap();
        let gt = load_map_file(&p, 0.5).unwrap();
        assert_eq!(gt.occupied(), [false, false, true, true, false, false]);
        assert_eq!(gt.spec().resolution(), 0.5);
        let mut p5 = b"P5 3 2\n#c\n255\n".to_vec();
        p5.extend([0, 255, 200, 130, 255, 127]);
        let p = dir.join("b.bin");
        std::fs::write(&p, &p5).unwrap();
        assert_eq!(load_map_file(&p, 0.5).unwrap().occupied(), gt.occupied());
        let mut p16 = b"P5\n3 2\n65535\n".to_vec();
        for v in [0u16, 65535, 50000, 33000, 65535, 32000] {
            p16.extend(v.to_be_bytes());
        }
        let p = dir.join("c.pgm");
        std::fs::write(&p, &p16).unwrap();
        assert_eq!(load_map_file(&p, 0.5).unwrap().occupied(), gt.occupied());
        let _ = std::fs::remove_dir_all(dir);
    }

    fn png_bytes(
        w: u32,
        h: u32,
        color: png::ColorType,
        depth: png::BitDepth,
        data: &[u8],
    ) -> Vec<u8> {
        png_bytes_with(w, h, color, depth, data, None)
    }

    fn png_bytes_with(
        w: u32,
        h: u32,
        color: png::ColorType,
        depth: png::BitDepth,
        data: &[u8],
        palette: Option<&[u8]>,
    ) -> Vec<u8> {
        let mut out = Vec::new();
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(color);
        enc.set_depth(depth);
        if let Some(p) = palette {
            enc.set_palette(p.to_vec());
        }
        let mut wr = enc.write_header().unwrap();
        wr.write_image_data(data).unwrap();
        wr.finish().unwrap();
        out
    }

    #[test]
    fn png_colour_types_become_luminance() {
        use png::{BitDepth, ColorType};
        let dir = tmp("png");
        // 2 × 1: left dark (wall), right light (free).
        let expect = [true, false];
        let cases: Vec<(&str, Vec<u8>)> = vec![
            ("grey", png_bytes(2, 1, ColorType::Grayscale, BitDepth::Eight, &[10, 240])),
            ("grey1", png_bytes(2, 1, ColorType::Grayscale, BitDepth::One, &[0b0100_0000])),
            ("grey16", png_bytes(2, 1, ColorType::Grayscale, BitDepth::Sixteen, &[0, 0, 255, 255])),
            (
                "greya",
                png_bytes(2, 1, ColorType::GrayscaleAlpha, BitDepth::Eight, &[10, 0, 240, 255]),
            ),
            ("rgb", png_bytes(2, 1, ColorType::Rgb, BitDepth::Eight, &[255, 0, 0, 200, 200, 100])),
            (
                "rgba",
                png_bytes(
                    2,
                    1,
                    ColorType::Rgba,
                    BitDepth::Eight,
                    &[0, 0, 0, 255, 255, 255, 255, 0],
                ),
            ),
            (
                "palette",
                png_bytes_with(
                    2,
                    1,
                    ColorType::Indexed,
                    BitDepth::Eight,
                    &[1, 0],
                    Some(&[250, 250, 250, 5, 5, 5]),
                ),
            ),
        ];
        for (name, bytes) in cases {
            let p = dir.join(format!("{name}.png"));
            std::fs::write(&p, &bytes).unwrap();
            let gt = load_map_file(&p, 0.1).unwrap();
            assert_eq!(gt.occupied(), expect, "{name}");
        }
        // Rows flip: a 1 × 2 image with a dark top pixel has its wall at iy = 1.
        let p = dir.join("tall.png");
        std::fs::write(&p, png_bytes(1, 2, ColorType::Grayscale, BitDepth::Eight, &[0, 255]))
            .unwrap();
        assert_eq!(load_map_file(&p, 0.1).unwrap().occupied(), [false, true]);
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn ros_yaml_semantics() {
        let dir = tmp("yaml");
        let mut p2 = b"P2 4 1 255\n0 100 220 255\n".to_vec();
        std::fs::write(dir.join("m.pgm"), &p2).unwrap();
        let write = |name: &str, text: &str| {
            let p = dir.join(name);
            std::fs::write(&p, text).unwrap();
            p
        };
        let base = "image: m.pgm  # relative\nresolution: 0.25\norigin: [-2.0, 1.5, 0.0]\n\
                    occupied_thresh: 0.65\nfree_thresh: 0.196\nextra_key: ignored\n";
        let p = write("a.yaml", &format!("{base}negate: 0\n"));
        let gt = load_map_file(&p, 1.0).unwrap();
        // p = (255 - v) / 255: 1.0, 0.61, 0.14, 0.0 → wall, unknown (wall), free, free.
        assert_eq!(gt.occupied(), [true, true, false, false]);
        assert_eq!((gt.spec().resolution(), gt.spec().origin()), (0.25, [-2.0, 1.5]));
        let p = write("b.yaml", &format!("{base}negate: 1\nmode: scale\n"));
        assert_eq!(load_map_file(&p, 1.0).unwrap().occupied(), [false, true, true, true]);
        p2 = b"P2 4 1 255\n0 10 50 255\n".to_vec();
        std::fs::write(dir.join("r.pgm"), &p2).unwrap();
        let p =
            write("c.yaml", &format!("{}negate: 0\nmode: raw\n", base.replace("m.pgm", "'r.pgm'")));
        // raw: p = v / 100 → 0, 0.1 free; 0.5 wall; 255 unknown (wall).
        assert_eq!(load_map_file(&p, 1.0).unwrap().occupied(), [false, false, true, true]);
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn unknown_grey_and_scale_mode_transparency_are_walls() {
        let dir = tmp("unknown");
        // map_saver's greys: 0 occupied, 205 unknown, 254 free.
        std::fs::write(dir.join("g.pgm"), b"P2 3 1 255\n0 205 254\n").unwrap();
        let yaml = |name: &str, image: &str, mode: &str| {
            let p = dir.join(name);
            let text = format!(
                "image: {image}\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n\
                 occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: {mode}\n"
            );
            std::fs::write(&p, text).unwrap();
            p
        };
        let gt = load_map_file(&yaml("g.yaml", "g.pgm", "trinary"), 1.0).unwrap();
        assert_eq!(gt.occupied(), [true, true, false], "unknown (205) is a wall");
        // White pixels, the second one half transparent.
        let rgba = png_bytes(
            2,
            1,
            png::ColorType::Rgba,
            png::BitDepth::Eight,
            &[255, 255, 255, 255, 255, 255, 255, 128],
        );
        std::fs::write(dir.join("a.png"), rgba).unwrap();
        let trinary = load_map_file(&yaml("t.yaml", "a.png", "trinary"), 1.0).unwrap();
        assert_eq!(trinary.occupied(), [false, false], "trinary ignores alpha");
        let scale = load_map_file(&yaml("s.yaml", "a.png", "scale"), 1.0).unwrap();
        assert_eq!(scale.occupied(), [false, true], "scale: not opaque is unknown");
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn yaml_errors_name_the_problem() {
        let dir = tmp("yaml_err");
        std::fs::write(dir.join("m.pgm"), b"P2 2 1 255\n0 255\n").unwrap();
        let good = "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n\
                    occupied_thresh: 0.65\nfree_thresh: 0.196\n";
        assert!(load_err_ok(&dir, "ok.yaml", good));
        let cases = [
            (good.replace("resolution: 0.05\n", ""), "missing required key `resolution`"),
            (good.replace("negate: 0\n", ""), "missing required key `negate`"),
            (good.replace("0.05", "fast"), "key `resolution` must be a finite number"),
            (good.replace("0.05", "-1"), "must be in [0.0001, 100] metres per pixel, got -1"),
            (good.replace("[0, 0, 0]", "[0, 0, 0.5]"), "yaw 0.5 is not supported"),
            (good.replace("[0, 0, 0]", "[0, 0"), "YAML syntax error at line"),
            (good.replace("[0, 0, 0]", "[0]"), "got 1 items"),
            (good.replace("[0, 0, 0]", "0"), "key `origin` must be a list [x, y, yaw]"),
            (good.replace("negate: 0", "negate: 2"), "`negate` must be 0 or 1"),
            (good.replace("0.196", "0.9"), "free_thresh ≤ occupied_thresh"),
            (format!("{good}mode: fancy\n"), "must be trinary, scale or raw"),
            (format!("{good}just text\n"), "YAML syntax error at line"),
            (format!("{good}image: x.pgm\n"), "key `image` is given twice"),
            (good.replace("m.pgm", "'m.pgm"), "YAML syntax error"),
        ];
        for (i, (text, want)) in cases.iter().enumerate() {
            let got = load_err(&dir, &format!("e{i}.yaml"), text.as_bytes());
            assert!(got.contains(want), "case {i}: `{got}` lacks `{want}`");
        }
        let missing = good.replace("m.pgm", "nope.pgm");
        let p = dir.join("missing.yaml");
        std::fs::write(&p, missing).unwrap();
        match load_map_file(&p, 1.0).unwrap_err() {
            CoreError::NotFound { what } => assert!(what.contains("nope.pgm"), "{what}"),
            other => panic!("{other:?}"),
        }
        let _ = std::fs::remove_dir_all(dir);
    }

    fn load_err_ok(dir: &Path, name: &str, text: &str) -> bool {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        load_map_file(&p, 1.0).is_ok()
    }

    #[test]
    fn malformed_images_are_clear_errors() {
        let dir = tmp("bad");
        let big = b"P5 10000 10000 255\n\0\0".to_vec();
        let cases: Vec<(&str, Vec<u8>, &str)> = vec![
            ("empty.pgm", vec![], "file is empty"),
            ("magic.pgm", b"GIF89a....".to_vec(), "not a PGM (P2/P5) or PNG image"),
            ("p6.pgm", b"P6 1 1 255\n\0\0\0".to_vec(), "unsupported Netpbm type P6"),
            ("zero.pgm", b"P5 0 4 255\n".to_vec(), "zero-size image (0×4 pixels)"),
            ("huge.pgm", big, "exceeds the limit"),
            ("overflow.pgm", b"P5 99999999999999999999999 2 255\n".to_vec(), "23 digits"),
            ("word.pgm", b"P2 3 x 255\n".to_vec(), "the height is not a decimal number"),
            ("short.pgm", b"P2 3 2\n".to_vec(), "ends before the maxval"),
            ("maxval.pgm", b"P5 1 1 70000\n\0".to_vec(), "maxval must be in 1..=65535"),
            ("trunc5.pgm", b"P5 3 2 255\n\0\0\0".to_vec(), "truncated pixel data: expected 6"),
            ("trunc2.pgm", b"P2 3 2 255\n1 2 3 4".to_vec(), "found 4"),
            ("nan.pgm", b"P2 2 1 255\n1 zz".to_vec(), "pixel 1 of the raster is not a decimal"),
            ("range.pgm", b"P2 2 1 100\n1 200".to_vec(), "pixel value 200 exceeds maxval 100"),
            ("walls.pgm", b"P2 2 1 255\n0 0".to_vec(), "no free cell"),
            ("bad.png", PNG_SIGNATURE.iter().copied().chain(*b"garbage").collect(), "PNG"),
        ];
        for (name, bytes, want) in cases {
            let got = load_err(&dir, name, &bytes);
            assert!(got.contains(want), "{name}: `{got}` lacks `{want}`");
        }
        // A PNG cut in the middle of its pixel data.
        let noise: Vec<u8> =
            (0..64 * 64 * 3u32).map(|i| u8::try_from(i * 7919 % 251).unwrap()).collect();
        let full = png_bytes(64, 64, png::ColorType::Rgb, png::BitDepth::Eight, &noise);
        let got = load_err(&dir, "cut.png", &full[..full.len() / 2]);
        assert!(got.contains("PNG"), "{got}");
        // Sparse 65 MiB file: rejected by size before reading.
        let p = dir.join("large.pgm");
        std::fs::File::create(&p).unwrap().set_len(MAX_MAP_FILE_BYTES + 1).unwrap();
        let got = message(&load_map_file(&p, 0.1).unwrap_err()).to_string();
        assert!(got.contains("over the limit"), "{got}");
        // Missing file and bad default resolution.
        match load_map_file(&dir.join("absent.png"), 0.1).unwrap_err() {
            CoreError::NotFound { what } => assert!(what.contains("absent.png"), "{what}"),
            other => panic!("{other:?}"),
        }
        let p = dir.join("ok.pgm");
        std::fs::write(&p, b"P2 1 1 255 255").unwrap();
        assert!(matches!(load_map_file(&p, 0.0), Err(CoreError::Config { .. })));
        assert!(matches!(load_map_file(&dir, 0.1), Err(CoreError::MapFile { .. })), "a directory");
        let _ = std::fs::remove_dir_all(dir);
    }
}
