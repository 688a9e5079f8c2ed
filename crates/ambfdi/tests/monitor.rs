//! The streaming monitor in the library: a fault present from the start alarms in its first
//! window and, when the machine is repaired mid-stream (the faulty loop switched back to the
//! healthy one), the alarm clears; the CUSUM thresholds follow the false-alarm target.

use std::cell::RefCell;

use ambfdi::diagnosis::{EvidenceSettings, train_detector};
use ambfdi::fault::{apply, parse_fault};
use ambfdi::monitor::{
    BaselineSettings, Monitor, MonitorEvent, MonitorSettings, charts, healthy_baseline,
};
use ambfdi::simulation::{RunOptions, SimulationPlan, View, run_switched};

#[test]
fn an_alarm_is_raised_named_and_cleared_when_the_fault_goes() {
    let cfg = ambfdi::config::load(None).unwrap();
    let mut settings = ambfdi::config::detector_settings(&cfg).unwrap();
    settings.training.samples = 60;
    settings.training.candidates = 1;
    let detector = train_detector(&cfg.rig, &settings, &|_| {}).unwrap();
    let baseline = healthy_baseline(
        &detector,
        View::True,
        4.0,
        &BaselineSettings::for_detector(&detector),
    )
    .unwrap();
    assert_eq!(baseline.windows.len(), 64);
    // A tighter target lowers every threshold.
    let strict = charts(&baseline, &MonitorSettings::default());
    let loose = charts(
        &baseline,
        &MonitorSettings {
            false_alarm_hours: 0.1,
            ..MonitorSettings::default()
        },
    );
    for (s, l) in strict.iter().zip(loose.iter()) {
        assert!(
            s.cusum.h >= l.cusum.h,
            "{}: {} < {}",
            s.name,
            s.cusum.h,
            l.cusum.h
        );
        assert!(s.sd > 0.0 && s.sd.is_finite());
    }
    let events = RefCell::new(Vec::new());
    let labels = detector.record_channels();
    let mut m = Monitor::new(
        &detector,
        &baseline,
        &labels,
        EvidenceSettings::for_detector(&detector, View::True),
        MonitorSettings::default(),
        0.0,
        Box::new(|e| {
            events.borrow_mut().push(e);
            Ok(())
        }),
    )
    .unwrap();
    let labels = m.labels().to_vec();
    let mut rig = cfg.rig.clone();
    rig.excitation.noise = rig.excitation.noise.at_level(30.0);
    let faulty = apply(&rig, &parse_fault("sensor-gain:z1=13000").unwrap()).unwrap();
    let plan = |r: &ambfdi::rig::Rig| {
        SimulationPlan::new(
            &r.closed_loop().unwrap(),
            &r.excitation,
            &labels,
            View::True,
            1e4,
        )
        .unwrap()
    };
    // Faulty for 3 windows, then repaired for 5.
    let options = RunOptions {
        seed: 4,
        n_samples: 320_000,
        stationary_start: true,
    };
    run_switched(
        &plan(&faulty),
        &plan(&rig),
        120_000,
        options,
        &mut m,
        &mut |_| {},
    )
    .unwrap();
    drop(m);
    let ev = events.into_inner();
    let windows: Vec<_> = ev
        .iter()
        .filter_map(|e| match e {
            MonitorEvent::Window(w) => Some(w),
            _ => None,
        })
        .collect();
    assert_eq!(windows.len(), 8);
    let alarms: Vec<_> = ev
        .iter()
        .filter_map(|e| match e {
            MonitorEvent::Alarm(a) => Some(a),
            _ => None,
        })
        .collect();
    assert_eq!(alarms.len(), 1, "{alarms:?}");
    assert_eq!(
        alarms[0].window, 0,
        "the fault is there from the first window"
    );
    assert_eq!(alarms[0].faults[0].key(), "sensor-gain:z1");
    let e = alarms[0].faults[0].estimate.unwrap();
    assert!((e.value - 13000.0).abs() < 100.0, "{e:?}");
    assert!(e.interval[0] <= e.value && e.value <= e.interval[1]);
    let clears: Vec<_> = ev
        .iter()
        .filter_map(|e| match e {
            MonitorEvent::Clear(c) => Some(c),
            _ => None,
        })
        .collect();
    assert_eq!(clears.len(), 1, "the repair clears the alarm: {ev:?}");
    // The capped sums come back to zero in about h / k healthy windows, one more when the
    // healthy residuals happen to be on the high side; the repair is at the start of window 3.
    let slowest = charts(&baseline, &MonitorSettings::default())
        .iter()
        .filter(|c| c.cusum.k > 0.0)
        .map(|c| c.cusum.h / c.cusum.k)
        .fold(0.0, f64::max);
    let latest = 3 + slowest.ceil() as u64 + 1;
    assert!(
        clears[0].window >= 3 && clears[0].window <= latest,
        "{:?} (h / k up to {slowest})",
        clears[0]
    );
    assert_eq!(clears[0].faults[0].key(), "sensor-gain:z1");
    assert!(windows.last().map(|w| !w.alarm).unwrap());
    assert_eq!(windows.last().unwrap().status.name(), "healthy");
}
