use super::*;

#[test]
fn atomic_write_replaces_and_leaves_no_temporary() {
    let dir = std::env::temp_dir().join(format!("forage-io-{}", std::process::id()));
    let p = dir.join("sub").join("a.bin");
    write_atomic(&p, b"one").unwrap();
    write_atomic(&p, b"two").unwrap();
    assert_eq!(std::fs::read(&p).unwrap(), b"two");
    let names: Vec<_> = std::fs::read_dir(p.parent().unwrap())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn png_size_mismatch_is_an_error() {
    assert!(encode_png(4, 4, png::ColorType::Rgb, &[0; 10]).is_err());
    assert!(check_size(10, 100, "x").is_err());
    let img = RgbImage::new(20, 10, [1, 2, 3]);
    let bytes = img.encode_png().unwrap();
    let dec = png::Decoder::new(std::io::Cursor::new(bytes));
    let r = dec.read_info().unwrap();
    assert_eq!((r.info().width, r.info().height), (20, 10));
}
