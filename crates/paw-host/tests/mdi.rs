//! Manual data input on the simulated board: modes carry over from line to line, a line the
//! interpreter refuses runs nothing and changes no mode.

mod common;

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use paw_gcode::{job, MachineConfig};
use paw_host::mdi::{Mdi, Ran};
use paw_host::{Silent, SIM_TICK_HZ};

#[test]
fn mdi_lines_keep_their_modes_and_a_refused_line_moves_nothing_and_changes_no_mode() {
    let cfg = MachineConfig::default();
    let (mut client, stop, h) = common::sim_board(false, false);
    client.connect(Duration::from_secs(5)).unwrap();
    let t = Duration::from_secs(3);
    for c in job::configure(&cfg, paw_host::SIM_TICK_HZ) {
        client.send(c, t).unwrap();
    }
    let mut mdi = Mdi::new(&cfg, [0.0; 4], SIM_TICK_HZ);
    let never = AtomicBool::new(false);
    let mut run = |mdi: &mut Mdi, line: &str| {
        let (job, _) = mdi.interpret(line).map_err(|e| e.msg)?;
        Ok::<_, String>(mdi.run(&mut client, &job, &Silent, &never).unwrap())
    };
    assert_eq!(run(&mut mdi, "G91 G21"), Ok(Ran::Done));
    assert_eq!(run(&mut mdi, "G1 X2 F600"), Ok(Ran::Done));
    let e = run(&mut mdi, "G90 G1 X1 Q5").unwrap_err();
    assert!(e.contains('Q'), "{e}");
    // Still relative (the refused line's G90 never took), still at F600.
    assert_eq!(run(&mut mdi, "G1 X0.5 Y1"), Ok(Ran::Done));
    let s = client.status(t).unwrap();
    assert_eq!(s.position[..2], [2_500, 1_000], "µm");
    stop.store(true, Ordering::Relaxed);
    h.join().unwrap();
}
