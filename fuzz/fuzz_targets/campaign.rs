//! The campaign reader (`compare --measured`) on arbitrary bytes: an error, never a panic;
//! every test it accepts is well formed (finite values, strictly increasing strain, columns of
//! equal length), which is what the comparison downstream relies on.
#![no_main]
use dem_cli::compare::campaign::{read_from, Measured};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(tests) = read_from(data, "fuzz") else {
        return;
    };
    for t in &tests {
        match t {
            Measured::Curve(c) => {
                assert_eq!(c.strain.len(), c.q.len());
                assert!(c.strain.windows(2).all(|w| w[0] < w[1]), "{c:?}");
                assert!(c.strain.iter().chain(&c.q).all(|v| v.is_finite()), "{c:?}");
                if let Some(l) = &c.lateral {
                    assert_eq!(l.len(), c.strain.len());
                    assert!(l.iter().all(|v| v.is_finite()), "{c:?}");
                }
            }
            Measured::Twhc(h) => {
                assert_eq!(h.pressure.len(), h.convergence.len());
                let all = h.pressure.iter().chain(&h.convergence);
                assert!(all.clone().all(|v| v.is_finite()), "{h:?}");
            }
            Measured::Scalar(s) => {
                assert!(s.properties.iter().all(|(_, v)| v.is_finite()), "{s:?}");
            }
        }
    }
});
