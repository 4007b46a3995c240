//! Pictures are drawn to the format their name says, with the title in them, and a picture
//! that cannot be drawn is an error, never a panic or an empty file.

use paw_arm::table::Table;
use paw_gcode::{job, parse_program, MachineConfig};
use paw_plot::{check_path, PlotError};

fn dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("paw-plot-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn profile() -> Table {
    let rows = (0..=10)
        .map(|i| {
            let t = f64::from(i) / 10.0;
            vec![t, t * t, 2.0 * t, 2.0]
        })
        .collect();
    Table {
        columns: ["t", "q", "qd", "qdd"].map(String::from).to_vec(),
        rows,
    }
}

#[test]
fn only_png_and_svg_names_are_taken() {
    assert!(check_path("a.png".as_ref()).is_ok() && check_path("b.svg".as_ref()).is_ok());
    for bad in ["c.jpg", "d", "e.PNG.txt"] {
        assert!(
            matches!(check_path(bad.as_ref()), Err(PlotError::Format(_))),
            "{bad}"
        );
    }
}

#[test]
fn a_profile_and_a_job_are_drawn_as_svg_with_their_titles() {
    let d = dir("svg");
    let p = d.join("profile.svg");
    paw_plot::profile::plot(&profile(), "a cubic test", &p).unwrap();
    let svg = std::fs::read_to_string(&p).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("a cubic test"));
    let cfg = MachineConfig::default();
    let prog = parse_program("t.gcode", "G0 X10\nG1 X20 Y5 F600\nG4 P0.5\n", &cfg);
    let job = job::build(&prog, &cfg, 200_000);
    let p = d.join("job.svg");
    let pic = paw_gcode::timeline::timeline(&job, None);
    paw_plot::job::plot(&pic, "a small job", &p).unwrap();
    let svg = std::fs::read_to_string(&p).unwrap();
    assert!(
        svg.contains("a small job") && svg.contains("<polyline"),
        "{}",
        &svg[..200]
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_png_is_a_png_and_a_table_without_time_is_refused() {
    let d = dir("png");
    let p = d.join("profile.png");
    paw_plot::profile::plot(&profile(), "png", &p).unwrap();
    let bytes = std::fs::read(&p).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    let mut no_t = profile();
    no_t.columns[0] = "time".into();
    let e = paw_plot::profile::plot(&no_t, "x", &d.join("bad.svg")).unwrap_err();
    assert!(matches!(e, PlotError::NoColumn("t")), "{e}");
    std::fs::remove_dir_all(&d).unwrap();
}
