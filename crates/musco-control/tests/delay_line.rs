//! Delay line: exactness on the communication grid, history and errors.

mod common;

use common::Rng;
use musco_control::{ControlError, DelayLine};

#[test]
fn delay_is_exact_on_the_grid() {
    // 25 ms at 1 ms: the sample pushed at k comes out bit for bit at k + 25.
    let (width, steps) = (3, 25);
    let initial = [1.5, -2.0, 0.25];
    let mut line = DelayLine::new(width, 0.025, 0.001, &initial).unwrap();
    assert_eq!(line.steps(), steps);
    let mut rng = Rng(7);
    let inputs: Vec<Vec<f64>> = (0..200)
        .map(|_| {
            (0..width)
                .map(|_| rng.range(-1.0, 1.0) * std::f64::consts::PI)
                .collect()
        })
        .collect();
    for (k, x) in inputs.iter().enumerate() {
        let y = line.push(x).unwrap().to_vec();
        let expected: &[f64] = if k >= steps {
            &inputs[k - steps]
        } else {
            &initial
        };
        assert_eq!(y, expected, "step {k}");
        assert_eq!(line.get_output(), expected);
    }
}

#[test]
fn zero_delay_passes_through_and_one_step_delays_by_one() {
    let mut line = DelayLine::new(2, 0.0, 0.01, &[0.0, 0.0]).unwrap();
    assert_eq!(line.push(&[1.0, 2.0]).unwrap(), [1.0, 2.0]);
    let mut line = DelayLine::new(2, 0.01, 0.01, &[9.0, 9.0]).unwrap();
    assert_eq!(line.push(&[1.0, 2.0]).unwrap(), [9.0, 9.0]);
    assert_eq!(line.push(&[3.0, 4.0]).unwrap(), [1.0, 2.0]);
}

#[test]
fn fill_sets_a_constant_history() {
    let mut line = DelayLine::new(1, 0.003, 0.001, &[0.0]).unwrap();
    line.push(&[5.0]).unwrap();
    line.fill(&[7.0]).unwrap();
    let out: Vec<f64> = (0..5).map(|k| line.push(&[k as f64]).unwrap()[0]).collect();
    assert_eq!(out, [7.0, 7.0, 7.0, 0.0, 1.0]);
}

#[test]
fn delay_off_the_grid_is_an_error() {
    let e = DelayLine::new(1, 0.0255, 0.001, &[0.0]).unwrap_err();
    assert!(
        matches!(e, ControlError::DelayNotMultipleOfStep { .. }),
        "{e}"
    );
    assert_eq!(e.argument(), Some("delay"));
    assert!(e.to_string().contains("not a multiple"));
    // Decimal steps whose ratio is whole up to rounding are accepted.
    assert_eq!(DelayLine::new(1, 0.3, 0.1, &[0.0]).unwrap().steps(), 3);
    assert_eq!(
        DelayLine::new(1, 0.01, -0.001, &[0.0])
            .unwrap_err()
            .argument(),
        Some("step")
    );
    assert_eq!(
        DelayLine::new(1, -0.01, 0.001, &[0.0])
            .unwrap_err()
            .argument(),
        Some("delay")
    );
}

#[test]
fn wrong_widths_name_the_argument() {
    assert_eq!(
        DelayLine::new(2, 0.01, 0.01, &[0.0])
            .unwrap_err()
            .argument(),
        Some("initial")
    );
    let mut line = DelayLine::new(2, 0.01, 0.01, &[0.0, 0.0]).unwrap();
    assert_eq!(
        line.push(&[1.0]).unwrap_err(),
        ControlError::Dimension {
            argument: "input",
            expected: 2,
            got: 1
        }
    );
    assert_eq!(
        line.fill(&[1.0, 2.0, 3.0]).unwrap_err().argument(),
        Some("values")
    );
}
