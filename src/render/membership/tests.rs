use super::*;

const FLL: &str = "InputVariable: x
  range: 0 4
  term: lo Ramp 1 0
  term: mid Triangle 0.5 2 3.5
  term: hi Ramp 3 4
InputVariable: free
  term: g Gaussian 0 1
OutputVariable: y
  range: -1 1
  defuzzifier: WeightedAverage
  term: neg Constant -0.5
  term: pos Constant 0.5
RuleBlock:
  rule: if x is lo then y is neg
";

fn count(img: &RgbImage, c: [u8; 3]) -> usize {
    img.data.chunks(3).filter(|p| p == &c).count()
}

#[test]
fn every_term_is_drawn_in_its_colour() {
    let e = Engine::from_fll(FLL).unwrap();
    let img = render_input(&e, 0, 600, 300).unwrap();
    for (k, c) in PALETTE.iter().take(3).enumerate() {
        assert!(count(&img, *c) > 200, "term {k} missing");
    }
    assert_eq!(count(&img, PALETTE[3]), 0);
    // An infinite range still gives a picture.
    let img = render_input(&e, 1, 400, 200).unwrap();
    assert!(count(&img, PALETTE[0]) > 100);
    let img = render_output(&e, 0, 600, 300).unwrap();
    assert!(count(&img, PALETTE[0]) > 50 && count(&img, PALETTE[1]) > 50);
    assert!(render_input(&e, 7, 600, 300).is_err());
}

#[test]
fn plot_engine_writes_one_png_per_variable() {
    let e = Engine::from_fll(FLL).unwrap();
    let dir = std::env::temp_dir().join(format!("forage-membership-{}", std::process::id()));
    let files = plot_engine(&e, &dir, 500, 250).unwrap();
    assert_eq!(files.len(), 3);
    for f in &files {
        let bytes = std::fs::read(f).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
