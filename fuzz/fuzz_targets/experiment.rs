//! Experiment files (`envs/NAME.ron`, `swirl experiment FILE.ron`): RON
//! through `swirl_lab::spec::load_text`, which parses and checks them.
//!
//! The first byte's low bit applies `--quick`. A file that loads must write
//! back as RON and load back equal; its lab is then assembled (sweep points
//! and every domain checked, `swirl_lab::lab::PaperLab::with_base`), as
//! `swirl experiment` does before it runs anything. None of it may panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use swirl_core::io::{Format, to_string};
use swirl_lab::Overrides;
use swirl_lab::lab::PaperLab;
use swirl_lab::spec::{Base, load_text};

fuzz_target!(|data: &[u8]| {
    let Some((&pick, rest)) = data.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    let overrides = Overrides {
        quick: pick & 1 == 1,
        ..Default::default()
    };
    let base = || Base::BuiltIn("envs".into());
    let Ok(exp) = load_text(text, "fuzz.ron", "fuzz".into(), base(), &overrides) else {
        return;
    };
    let written = to_string(&exp.file, Format::Ron).unwrap();
    let back = load_text(
        &written,
        "fuzz.ron",
        "fuzz".into(),
        base(),
        &Default::default(),
    )
    .unwrap();
    assert_eq!(back.file, exp.file);
    let _ = exp.file.fingerprint_text();
    let _ = exp.file.budget.train_budget();
    if let Ok(lab) = PaperLab::with_base(exp.file.clone(), "fuzz.ron", base()) {
        assert!(!lab.points().is_empty());
        let _ = lab.demo_domain().name();
    }
});
