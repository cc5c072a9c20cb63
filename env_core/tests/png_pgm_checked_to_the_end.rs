//! Bug: images said to be "checked to the end, every CRC" were not. A PNG with a wrong `tEXt`
//! CRC (the decoder skips ancillary chunks whose CRC fails), a wrong zlib Adler-32 (not
//! verified by default), an `IDAT` chunk or junk after `IEND` (the decoder stops at `IEND`),
//! or more `IDAT` data than the image needs (the decoder stops once it has its pixels) all
//! loaded, and so did a binary PGM with a comment glued to its maxval (`255#x`), whose raster
//! then began inside the comment. Each is now refused, naming what is wrong.

use std::path::PathBuf;

use env_core::world::load_map_file;
use env_core::CoreError;

mod common;

fn folder(name: &str) -> PathBuf {
    common::fresh_dir("strict", name)
}

/// A PNG chunk with its length and a correct CRC.
fn chunk(kind: &[u8], data: &[u8]) -> Vec<u8> {
    let mut out = u32::try_from(data.len()).unwrap().to_be_bytes().to_vec();
    out.extend(kind);
    out.extend(data);
    out.extend(crc32fast::hash(&out[4..]).to_be_bytes());
    out
}

fn ihdr(w: u32, h: u32, interlaced: bool) -> Vec<u8> {
    let mut data = w.to_be_bytes().to_vec();
    data.extend(h.to_be_bytes());
    // 8-bit greyscale, deflate, adaptive filtering.
    data.extend([8, 0, 0, 0, u8::from(interlaced)]);
    chunk(b"IHDR", &data)
}

/// The filtered rows of the 2 × 1 grey image [10, 240] (filter type 0, none).
const RAW: [u8; 3] = [0, 10, 240];

/// A PNG of the signature, IHDR of a 2 × 1 grey image, and `chunks`.
fn png(chunks: &[Vec<u8>]) -> Vec<u8> {
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    out.extend(ihdr(2, 1, false));
    for c in chunks {
        out.extend(c);
    }
    out
}

fn idat(raw: &[u8]) -> Vec<u8> {
    chunk(b"IDAT", &fdeflate::compress_to_vec(raw))
}

fn iend() -> Vec<u8> {
    chunk(b"IEND", &[])
}

/// The message of loading `bytes` as `name`, which must fail with a map-file error.
fn refused(dir: &std::path::Path, name: &str, bytes: &[u8]) -> String {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    match load_map_file(&p, 0.1) {
        Err(CoreError::MapFile { message, .. }) => message,
        Err(other) => panic!("{name}: expected a map file error, got {other}"),
        Ok(_) => panic!("{name}: expected the image refused, it loaded"),
    }
}

#[test]
fn a_well_formed_png_still_loads() {
    let dir = folder("good");
    let p = dir.join("good.png");
    let text = chunk(b"tEXt", b"Comment\0a map");
    std::fs::write(&p, png(&[text, idat(&RAW), iend()])).unwrap();
    let gt = load_map_file(&p, 0.1).expect("a valid PNG with a tEXt chunk loads");
    assert_eq!(gt.occupied(), [true, false], "grey 10 is a wall, grey 240 free");
    // IDAT data split over several chunks is one stream.
    let z = fdeflate::compress_to_vec(&RAW);
    let parts: Vec<Vec<u8>> = z.chunks(3).map(|c| chunk(b"IDAT", c)).chain([iend()]).collect();
    std::fs::write(&p, png(&parts)).unwrap();
    assert_eq!(load_map_file(&p, 0.1).unwrap().occupied(), [true, false], "split IDAT loads");
}

#[test]
fn an_interlaced_png_is_measured_by_its_passes() {
    // 3 × 3, walls on the diagonal from the top left; Adam7 passes 1, 4, 5, 6, 7 hold pixels.
    let px = |x: usize, y: usize| if x == y { 0u8 } else { 255 };
    let mut raw = Vec::new();
    for row in [
        vec![px(0, 0)],
        vec![px(2, 0)],
        vec![px(0, 2), px(2, 2)],
        vec![px(1, 0)],
        vec![px(1, 2)],
        vec![px(0, 1), px(1, 1), px(2, 1)],
    ] {
        raw.push(0);
        raw.extend(row);
    }
    let mut bytes = b"\x89PNG\r\n\x1a\n".to_vec();
    bytes.extend(ihdr(3, 3, true));
    bytes.extend(chunk(b"IDAT", &fdeflate::compress_to_vec(&raw)));
    bytes.extend(iend());
    let dir = folder("interlaced");
    let p = dir.join("adam7.png");
    std::fs::write(&p, &bytes).unwrap();
    let gt = load_map_file(&p, 0.1).expect("an interlaced PNG of the right size loads");
    // Grid order, iy up: the bottom image row first.
    let want = [false, false, true, false, true, false, true, false, false];
    assert_eq!(gt.occupied(), want, "the diagonal, flipped to iy up");
}

#[test]
fn a_wrong_ancillary_crc_is_refused() {
    let dir = folder("crc");
    let mut text = chunk(b"tEXt", b"Comment\0a map");
    let last = text.len() - 1;
    text[last] ^= 0xff;
    let got = refused(&dir, "text_crc.png", &png(&[text, idat(&RAW), iend()]));
    assert!(got.contains("CRC of its tEXt chunk"), "expected the tEXt CRC named, got `{got}`");
}

#[test]
fn a_wrong_adler32_is_refused() {
    let dir = folder("adler");
    let mut z = fdeflate::compress_to_vec(&RAW);
    let last = z.len() - 1;
    z[last] ^= 0x01;
    let got = refused(&dir, "adler.png", &png(&[chunk(b"IDAT", &z), iend()]));
    assert!(got.contains("not a valid zlib stream"), "expected the zlib check, got `{got}`");
    assert!(got.contains("WrongChecksum"), "expected the checksum named, got `{got}`");
}

#[test]
fn chunks_or_bytes_after_iend_are_refused() {
    let dir = folder("after");
    let got = refused(&dir, "idat_after.png", &png(&[idat(&RAW), iend(), idat(&RAW)]));
    assert!(got.contains("bytes follow its IEND chunk"), "IDAT after IEND: got `{got}`");
    let mut junk = png(&[idat(&RAW), iend()]);
    junk.extend(b"junk");
    let got = refused(&dir, "junk.png", &junk);
    assert!(got.contains("4 bytes follow its IEND chunk"), "junk after IEND: got `{got}`");
    let got = refused(&dir, "no_iend.png", &png(&[idat(&RAW)]));
    assert!(got.contains("ends before its IEND chunk"), "no IEND: got `{got}`");
    let got = refused(&dir, "full_iend.png", &png(&[idat(&RAW), chunk(b"IEND", b"x")]));
    assert!(got.contains("IEND chunk is not empty"), "a non-empty IEND: got `{got}`");
}

#[test]
fn idat_data_must_be_exactly_the_image() {
    let dir = folder("excess");
    // More pixel data than the image needs.
    let got = refused(&dir, "long.png", &png(&[idat(&[0, 10, 240, 0, 1, 2]), iend()]));
    assert!(got.contains("inflates to more than the 3 bytes"), "excess data: got `{got}`");
    // Bytes after the end of the zlib stream.
    let mut z = fdeflate::compress_to_vec(&RAW);
    z.extend(b"extra");
    let got = refused(&dir, "trailing.png", &png(&[chunk(b"IDAT", &z), iend()]));
    assert!(got.contains("after the end of the zlib stream"), "trailing data: got `{got}`");
    // Less pixel data than the image needs.
    let got = refused(&dir, "short.png", &png(&[idat(&[0, 10]), iend()]));
    assert!(got.contains("inflates to 2 bytes, the image needs 3"), "short data: got `{got}`");
    // IDAT chunks with another chunk between them.
    let z = fdeflate::compress_to_vec(&RAW);
    let (a, b) = z.split_at(4);
    let text = chunk(b"tEXt", b"Comment\0between");
    let got =
        refused(&dir, "apart.png", &png(&[chunk(b"IDAT", a), text, chunk(b"IDAT", b), iend()]));
    assert!(got.contains("IDAT chunks are not consecutive"), "IDATs apart: got `{got}`");
}

#[test]
fn a_comment_glued_to_a_binary_pgm_maxval_is_refused() {
    let dir = folder("pgm");
    let got = refused(&dir, "glued.pgm", b"P5 2 1 255#x\n\x00\xff");
    assert!(
        got.contains("maxval must be followed by one whitespace byte"),
        "expected the delimiter rule, got `{got}`"
    );
    let got = refused(&dir, "nothing.pgm", b"P5 2 1 255");
    assert!(got.contains("maxval must be followed"), "a header with no raster: got `{got}`");
    // In an ASCII PGM the comment is a comment: the values after it are the raster.
    let p = dir.join("ascii.pgm");
    std::fs::write(&p, b"P2 2 1 255#x\n0 255\n").unwrap();
    assert_eq!(load_map_file(&p, 0.1).unwrap().occupied(), [true, false], "P2 reads past it");
}

#[test]
fn every_damaged_byte_is_an_error_or_a_valid_image_never_a_panic() {
    let dir = folder("damage");
    let good = png(&[chunk(b"tEXt", b"Comment\0a map"), idat(&RAW), iend()]);
    let p = dir.join("damaged.png");
    for at in 0..good.len() {
        for (i, bytes) in [good[..at].to_vec(), {
            let mut b = good.clone();
            b[at] ^= 0x5a;
            b
        }]
        .iter()
        .enumerate()
        {
            std::fs::write(&p, bytes).unwrap();
            match load_map_file(&p, 0.1) {
                // Whatever loads has the right pixels: never a wrong map silently.
                Ok(gt) => assert_eq!(gt.occupied(), [true, false], "byte {at} (case {i})"),
                Err(CoreError::MapFile { .. }) => {}
                Err(other) => {
                    panic!("byte {at} (case {i}): expected a map file error, got {other}")
                }
            }
        }
    }
}
