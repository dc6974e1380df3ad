use super::*;

#[test]
fn cma_budget_is_never_exceeded_and_windows_average_rows() {
    for (budget, max_steps) in [(400_000, 700), (3000, 40), (100, 700)] {
        let o = cma_options(1, budget, max_steps);
        let per = (o.popsize * o.episodes * max_steps) as u64;
        assert!(o.iterations >= 1);
        assert!(o.iterations == 1 || o.iterations as u64 * per <= budget);
        assert!((o.iterations as u64 + 1) * per > budget);
    }
    let row = |x: f64, r: f64| (x, [0.0, r, 0.0, 0.0, 0.0]);
    let c = [
        row(10.0, 1.0),
        row(20.0, 3.0),
        row(30.0, f64::NAN),
        row(40.0, 8.0),
    ];
    assert_eq!(window_mean(&c, 1, 5.0, 20.0), 2.0);
    assert_eq!(window_mean(&c, 1, 10.0, 40.0), 5.5);
    assert!(window_mean(&c, 1, 40.0, 50.0).is_nan());
}
