//! The report's physics on the reference rig: the model's noise PSD integrates to the Lyapunov
//! variance; the Welch spectrum of a simulated record agrees with the model's PSD and unbalance
//! line; mode shapes carry the slopes the Hermite drawing needs; the Campbell tracks cross 1x; and
//! the per-window MSD pools to the record's MSD.

use std::sync::OnceLock;

use ambfdi::analysis::{
    ModalSettings, campbell, covariance, crossings, modal_analysis, model_spectrum, noise_psd,
    track_modes,
};
use ambfdi::config::{DEFAULT_RIG, detector_settings, parse};
use ambfdi::correlation::WelchSink;
use ambfdi::diagnosis::{
    Detector, RecordSettings, network_msd, simulate_evidence, train_detector, window_msd,
};
use ambfdi::fault::{apply, parse_fault};
use ambfdi::rig::Rig;
use ambfdi::simulation::{RunOptions, SimulationPlan, View, run};

fn rig() -> Rig {
    parse(DEFAULT_RIG, "default").unwrap().rig
}

fn detector() -> &'static Detector {
    static D: OnceLock<Detector> = OnceLock::new();
    D.get_or_init(|| {
        let cfg = parse(DEFAULT_RIG, "default").unwrap();
        let mut s = detector_settings(&cfg).unwrap();
        s.training.samples = 60;
        s.training.candidates = 1;
        train_detector(&cfg.rig, &s, &|_| {}).unwrap()
    })
}

/// The PSD integrated over 0..inf on a fine logarithmic grid (trapezoid in ln f, with the f^-4
/// tail of a displacement above the grid) equals the Lyapunov variance.
#[test]
fn the_psd_integrates_to_the_lyapunov_variance() {
    let rig = rig();
    let cl = rig.closed_loop().unwrap();
    let c = covariance(&cl, &rig.excitation).unwrap();
    let labels = ["z1", "y4", "z2"];
    let idx: Vec<usize> = labels.iter().map(|l| cl.state_index(l).unwrap()).collect();
    let (f0, f1, step) = (1e-3f64, 1e5f64, 2e-3f64);
    let n = ((f1 / f0).ln() / step).ceil() as usize;
    let f: Vec<f64> = (0..=n).map(|i| f0 * (step * i as f64).exp()).collect();
    let g = noise_psd(&cl, c.noise_intensity, &idx, &f).unwrap();
    for (row, (&s, l)) in g.iter().zip(idx.iter().zip(labels)) {
        let mut integral = row[0] * f0;
        for i in 1..f.len() {
            integral += 0.5 * (row[i] * f[i] + row[i - 1] * f[i - 1]) * step;
        }
        integral += row[f.len() - 1] * f1 / 3.0;
        let var = c.p_noise[(s, s)];
        assert!(
            ((integral - var) / var).abs() < 2e-3,
            "{l}: integral {integral:e}, Lyapunov {var:e}"
        );
    }
    // Linear in the intensity; bad inputs are refused.
    let a = noise_psd(&cl, 1.0, &idx[..1], &[37.0]).unwrap()[0][0];
    let b = noise_psd(&cl, 3.0, &idx[..1], &[37.0]).unwrap()[0][0];
    assert!((b / a - 3.0).abs() < 1e-12);
    assert!(noise_psd(&cl, 1.0, &[10_000], &[1.0]).is_err());
    assert!(noise_psd(&cl, 1.0, &idx, &[-1.0]).is_err());
    assert!(model_spectrum(&cl, &rig.excitation, &[], &["nope".into()], &[1.0]).is_err());
}

/// 20 s of the healthy machine at 30 % noise: the averaged spectrum at z1 reads the model's
/// unbalance line at 50 Hz and, away from the line, the model's noise PSD (within the scatter of
/// about 40 averages).
#[test]
fn a_simulated_spectrum_matches_the_model() {
    let rig = rig();
    let cl = rig.closed_loop().unwrap();
    let labels = vec!["z1".to_string(), "y4".to_string()];
    let plan = SimulationPlan::new(&cl, &rig.excitation, &labels, View::True, 1e4).unwrap();
    let mut sink = WelchSink::new(labels.clone(), 8000, 1e4);
    let opts = RunOptions {
        seed: 7,
        n_samples: 200_000,
        stationary_start: true,
    };
    run(&plan, opts, &mut sink, &mut |_| {}).unwrap();
    let a = sink.finish();
    assert_eq!(a.segments, 49);
    let bins: Vec<usize> = (8usize..400)
        .step_by(8)
        .filter(|k| k.abs_diff(40) > 6)
        .collect();
    let f: Vec<f64> = bins.iter().map(|&k| a.frequency(k)).collect();
    let m = model_spectrum(&cl, &rig.excitation, &[], &labels, &f).unwrap();
    for (c, label) in labels.iter().enumerate() {
        let line = m.lines[0].amplitude[c];
        let got = a.amplitude(c, 40);
        assert!(
            (got / line - 1.0).abs() < 0.02,
            "{label}: 1x {got:e} vs {line:e}"
        );
        let ratio: Vec<f64> = bins
            .iter()
            .zip(&m.psd[c])
            .map(|(&k, g)| a.psd(c, k) / g)
            .collect();
        let mean = ratio.iter().sum::<f64>() / ratio.len() as f64;
        assert!((mean - 1.0).abs() < 0.06, "{label}: mean ratio {mean}");
    }
}

#[test]
fn mode_shapes_carry_their_slopes_and_tracks_cross_1x() {
    let rig = rig();
    let m = modal_analysis(&rig.closed_loop().unwrap(), &ModalSettings { shapes: true }).unwrap();
    let s = m.modes[0].shape.as_ref().unwrap();
    assert_eq!((s.y.len(), s.phi.len(), s.theta.len()), (4, 4, 4));
    let line = rig.rotor.deflection_line(
        &s.y.iter().map(|v| v[0]).collect::<Vec<_>>(),
        &s.phi.iter().map(|v| v[0]).collect::<Vec<_>>(),
        10,
    );
    assert_eq!(line.unwrap().len(), 31);
    let speeds: Vec<f64> = (0..=24).map(|i| 150.0 * i as f64).collect();
    let c = campbell(&rig, &speeds, false).unwrap();
    let tracks = track_modes(&c, &|m| {
        m.mechanical_fraction >= 0.1 && m.damping_ratio < 0.9
    });
    // The rigid-body modes (20-36 Hz) cross 1x in 0-3600 rpm, where 1x reaches 60 Hz.
    assert!(tracks.iter().all(|t| !t.points.is_empty()));
    let x = crossings(&tracks, &[1.0]);
    assert!(!x.is_empty());
    for c in &x {
        assert!((c.frequency_hz - c.speed_rpm / 60.0).abs() < 1e-9);
        assert!(c.speed_rpm > 900.0 && c.speed_rpm < 2400.0, "{c:?}");
    }
}

/// The per-window MSD of a faulty record, pooled with the weights R_meas^2 of each window, is
/// the record's MSD; one window alone is the MSD of that window.
#[test]
fn per_window_msd_pools_to_the_record_msd() {
    let d = detector();
    let faulty = apply(&rig(), &parse_fault("sensor-gain:z1=16000").unwrap()).unwrap();
    let settings = RecordSettings {
        windows: 3,
        window_s: 1.0,
        ..Default::default()
    };
    let ev = simulate_evidence(d, &faulty, &settings).unwrap();
    let per = window_msd(d, &ev.windows).unwrap();
    for n in &d.networks {
        let name = &n.spec.name;
        let v = &per[name];
        assert_eq!(v.len(), 3);
        let level = d.calibration.healthy_level[name];
        let all = network_msd(n, &ev.windows, level).unwrap().msd_percent;
        let out = ev
            .windows
            .correlations
            .iter()
            .position(|c| *c == n.spec.output)
            .unwrap();
        let (mut num, mut den) = (0.0, 0.0);
        for (w, row) in v.iter().zip(&ev.windows.rows) {
            let meas = row[out];
            num += (w / 100.0 * meas).powi(2);
            den += meas * meas;
        }
        let pooled = 100.0 * (num / den).sqrt();
        assert!(
            (pooled - all).abs() < 1e-9 * all.max(1e-6),
            "{name}: {pooled} vs {all}"
        );
    }
    assert!(per["A1c"].iter().all(|m| *m > 10.0), "{per:?}");
}

/// The active fits block by block: a sensor-gain fault at z4 reads about -15.8 % in every block,
/// the healthy z1 near 0, each block of 20 periods (4 s) fitted alone.
#[test]
fn the_active_trend_follows_the_fault_in_every_block() {
    use ambfdi::bearing::AxisId;
    use ambfdi::diagnosis::active::{active_trend, build_active};
    use ambfdi::excitation::InjectionSettings;
    use ambfdi::fault::FaultKind;
    let axes = vec![AxisId::parse("z1").unwrap(), AxisId::parse("z4").unwrap()];
    let ad = build_active(&rig(), &InjectionSettings::multisine(axes), 1e4, 4.0, 1).unwrap();
    let d = Detector::active_only(&rig(), ad.clone());
    let faulty = apply(&rig(), &parse_fault("sensor-gain:z4=16000").unwrap()).unwrap();
    let settings = RecordSettings {
        windows: 3,
        ..Default::default()
    };
    let ev = simulate_evidence(&d, &faulty, &settings).unwrap();
    let spectra = ev.spectra.as_ref().unwrap();
    let blocks = active_trend(&ad, spectra, View::True, 20).unwrap();
    assert_eq!(blocks.len(), spectra.periods.len() / 20);
    assert!((blocks[1].start_s - 4.0).abs() < 1e-12 && (blocks[1].end_s - 8.0).abs() < 1e-12);
    for b in &blocks {
        let ks = |axis: &str| {
            b.estimates
                .iter()
                .find(|e| e.axis.label() == axis && e.kind == FaultKind::SensorGain)
                .unwrap()
        };
        let z4 = ks("z4");
        assert!((z4.deviation_percent + 15.79).abs() < 0.5, "{z4:?}");
        assert!(z4.interval[0] < z4.value && z4.value < z4.interval[1]);
        assert!(ks("z1").deviation_percent.abs() < 0.5, "{:?}", ks("z1"));
        assert!((z4.tolerance_percent - 1.0).abs() < 1e-12);
    }
}
