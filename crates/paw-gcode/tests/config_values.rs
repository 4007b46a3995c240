//! Configuration values out of range are refused with the range, never clamped or dropped.

use paw_gcode::MachineConfig;

fn refused(text: &str) -> String {
    MachineConfig::from_toml("m.toml", text)
        .map(|_| String::new())
        .unwrap_or_else(|e| e.to_string())
}

#[test]
fn an_arc_tolerance_outside_its_range_is_refused_naming_the_range() {
    for bad in ["1e-9", "1e9", "inf", "0"] {
        let e = refused(&format!("arc_tolerance = {bad}\n"));
        assert!(
            e.contains("arc_tolerance") && e.contains("0.000001…1 mm"),
            "{bad}: {e}"
        );
    }
    assert_eq!(refused("arc_tolerance = 0.002\n"), "");
}

#[test]
fn an_infinite_junction_deviation_is_refused() {
    let e = refused("junction_deviation = inf\n");
    assert!(
        e.contains("junction_deviation") && e.contains("outside (0, 5]"),
        "{e}"
    );
}

#[test]
fn soft_limits_with_a_third_value_or_infinities_are_refused() {
    let e = refused("[axis.x]\nsoft_limits = [0.0, 1.0, 2.0]\n");
    assert!(e.contains("two values") && e.contains("gives 3"), "{e}");
    let e = refused("[axis.x]\nsoft_limits = [0.0, inf]\n");
    assert!(e.contains("finite"), "{e}");
    assert_eq!(refused("[axis.x]\nsoft_limits = [0.0, 200.0]\n"), "");
}

#[test]
fn a_feed_the_step_rate_allows_to_within_its_margin_is_not_called_capped() {
    use paw_gcode::interp::Move;
    let cfg = MachineConfig::default();
    let hz = 200_000;
    // X alone: its step rate over its steps per mm is the fastest it can go.
    let fastest = cfg.max_step_rate(0, hz) / cfg.steps_per_mm(0) * 60.0;
    let mv = |feed: f64| Move {
        from: [0.0; 4],
        to: [10.0, 0.0, 0.0, 0.0],
        feed,
        rapid: false,
        ramp: 0.0,
        line: 1,
    };
    let mut cfg = cfg;
    cfg.axes[0].max_feed = fastest * 2.0;
    assert_eq!(
        paw_gcode::lookahead::limits(&mv(fastest), &cfg, hz).capped,
        None
    );
    assert_eq!(
        paw_gcode::lookahead::limits(&mv(fastest * 1.05), &cfg, hz).capped,
        Some(0)
    );
}

#[test]
fn the_sample_config_in_the_docs_is_one_the_config_reads() {
    let doc = include_str!("../../../docs/gcode.md");
    let start = doc.find("```toml\nport = ").expect("the sample config") + "```toml\n".len();
    let text = &doc[start..start + doc[start..].find("```").unwrap()];
    // Every key once, each in its table (top-level keys under `[axis.x]` were refused).
    let cfg = MachineConfig::from_toml("docs/gcode.md", text);
    assert!(cfg.is_ok(), "{:?}", cfg.err().map(|e| e.to_string()));
}
