// Plausible numbers for the dev mock: a two-inertia joint (the default profile's parameters),
// simulated for backdrive runs and evaluated analytically for Bode curves. It exists so that the
// dashboard's plots show realistic shapes; the daemon's rt_core is the real model.

export const PROFILES = {
  default: {
    name: 'default',
    description: 'Simulated geared joint with torsion torque sensor (dissertation, reconstructed set)',
    period_s: 125e-6,
    plant: { Kt_Nm_A: 0.49, Jm_kgm2: 1.44e-4, Dm_Nms_rad: 9.8e-4, Jl_kgm2: 0.1552, Ks_Nm_rad: 1.258e4,
      Rg: 50, Ke_Nm_rad: 2592, g_trq_rad_s: 6280, g_acc_rad_s: 6280 },
    limits: { current_A: 12, torsion_torque_Nm: 30, load_velocity_rad_s: 10, load_angle_min_rad: -3.2,
      load_angle_max_rad: 3.2, disturbance_torque_Nm: 20 },
  },
  printed: {
    name: 'printed',
    description: 'Lighter printed joint (lower stiffness)',
    period_s: 125e-6,
    plant: { Kt_Nm_A: 0.2, Jm_kgm2: 5e-5, Dm_Nms_rad: 4e-4, Jl_kgm2: 0.05, Ks_Nm_rad: 3000,
      Rg: 30, Ke_Nm_rad: 800, g_trq_rad_s: 3000, g_acc_rad_s: 3000 },
    limits: { current_A: 6, torsion_torque_Nm: 10, load_velocity_rad_s: 8, load_angle_min_rad: -3.2,
      load_angle_max_rad: 3.2, disturbance_torque_Nm: 8 },
  },
};

/** Deterministic noise (mulberry32 + Box-Muller), so that a seed gives the same samples. */
export function rng(seed) {
  let a = (seed >>> 0) || 1;
  const uniform = () => {
    a = (a + 0x6d2b79f5) >>> 0;
    let t = a;
    t = Math.imul(t ^ (t >>> 15), t | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
  const normal = () => Math.sqrt(-2 * Math.log(uniform() + 1e-12)) * Math.cos(2 * Math.PI * uniform());
  return { uniform, normal };
}

// How much of the reflected motor inertia a controller hides from the load (0: none; the
// back-drivability controllers of the dissertation approach 1 below their bandwidth).
function compensation(controller) {
  const table = { none: 0, velocity_pi: -0.5, dob: 0.6, ltc_dob: 0.8, rrc_ltc: 0.85, ttc_mnc: 0.9,
    ttc_pid: 0.85, errc_ltc: 0.9, force_impulse: 0.7, force_impulse_ltc: 0.9 };
  return table[controller] ?? 0.5;
}

// Torsional damping of the spring [N·m·s/rad] (not in the profile; keeps the mock's resonance
// peak near 20 dB as on a real harmonic drive).
const DS_NMS_RAD = 4;

const cx = {
  mul: (a, b) => [a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0]],
  div: (a, b) => {
    const d = b[0] * b[0] + b[1] * b[1];
    return [(a[0] * b[0] + a[1] * b[1]) / d, (a[1] * b[0] - a[0] * b[1]) / d];
  },
  add: (a, b) => [a[0] + b[0], a[1] + b[1]],
};

/** Load acceleration per disturbance torque, a_l/τd(jw) [1/kg·m²], with a controller that
 *  scales the reflected motor inertia and damping by (1 - c) below its bandwidth g. */
export function gbf(plant, controller, w, g = 300) {
  const c = compensation(controller);
  const Jr = plant.Jm_kgm2 * plant.Rg ** 2;
  const Dr = plant.Dm_Nms_rad * plant.Rg ** 2;
  const s = [0, w];
  // (1 - c * g/(s+g)): the compensation fades above g.
  const hp = cx.add([1, 0], cx.mul([-c, 0], cx.div([g, 0], cx.add(s, [g, 0]))));
  const s2 = cx.mul(s, s);
  const motor = cx.mul(hp, cx.add(cx.mul([Jr, 0], s2), cx.mul([Dr, 0], s))); // (J's² + D's)
  const ks = [plant.Ks_Nm_rad, DS_NMS_RAD * w];
  const springSide = cx.div(cx.mul(ks, motor), cx.add(motor, ks));
  const den = cx.add(cx.mul([plant.Jl_kgm2, 0], s2), springSide);
  return cx.div(s2, den);
}

export function logspace(lo, hi, n) {
  const a = Math.log10(lo);
  const b = Math.log10(hi);
  return Array.from({ length: n }, (_, i) => 10 ** (a + ((b - a) * i) / (n - 1)));
}

const db = (z) => 20 * Math.log10(Math.hypot(z[0], z[1]));
const deg = (z) => (Math.atan2(z[1], z[0]) * 180) / Math.PI;

function unwrap(phases) {
  const out = phases.slice();
  for (let i = 1; i < out.length; i++) {
    while (out[i] - out[i - 1] > 180) out[i] -= 360;
    while (out[i] - out[i - 1] < -180) out[i] += 360;
  }
  return out;
}

export function bodeCurve(plant, controller, w) {
  const h = w.map((wi) => gbf(plant, controller, wi));
  return { mag_db: h.map(db), phase_deg: unwrap(h.map(deg)) };
}

/** The measured FRF of a backdrive or frf run: the analytic curve with estimation noise,
 *  coherence dipping where the response is weak (antiresonance) and at the band edges. */
export function measuredFrf(plant, controller, seed, wMin = 1, wMax = 3000) {
  const r = rng(seed + 17);
  const w = logspace(wMin, wMax, 300);
  const analytic = bodeCurve(plant, controller, w);
  const sorted = [...analytic.mag_db].sort((a, b) => a - b);
  const median = sorted[Math.floor(sorted.length / 2)];
  const coherence = w.map((wi, i) => {
    // Weak output (antiresonance, and the damping-limited low end) lowers the coherence.
    const weak = Math.max(0, (median - analytic.mag_db[i] - 3) / 15);
    const edge = wi > 0.6 * wMax ? (wi / wMax - 0.6) : 0;
    return Math.max(0.05, Math.min(1, 0.995 - 0.6 * weak - edge - 0.01 * Math.abs(r.normal())));
  });
  const mag = analytic.mag_db.map((m, i) => m + r.normal() * (0.15 + 2.5 * (1 - coherence[i])));
  const phase = analytic.phase_deg.map((p, i) => p + r.normal() * (1 + 15 * (1 - coherence[i])));
  const Jr = plant.Jm_kgm2 * plant.Rg ** 2;
  return {
    input: 'tau_d_Nm',
    output: 'a_l_rad_s2',
    w_rad_s: w,
    measured: { mag_db: mag, phase_deg: phase, coherence },
    analytic,
    analytic_model: `${controller} on the mock's two-inertia model`,
    ideal_mag_db: 20 * Math.log10(1 / plant.Jl_kgm2),
    identified: {
      Jl_kgm2: plant.Jl_kgm2 * (1 + 0.03 * r.normal()),
      Ks_Nm_rad: plant.Ks_Nm_rad * (1 + 0.03 * r.normal()),
      omega_r_rad_s: Math.sqrt(plant.Ks_Nm_rad * (1 / plant.Jl_kgm2 + 1 / Jr)),
    },
  };
}

/** Disturbance torque τd(t) [N·m] of a backdrive plan. */
function disturbance(d, duration) {
  const shape = d?.shape || 'chirp';
  if (shape === 'sine') return (t) => d.amplitude_Nm * Math.sin(2 * Math.PI * d.freq_hz * t);
  if (shape === 'impulse') {
    return (t) => {
      const t0 = 0.1;
      return t >= t0 && t < t0 + d.width_s ? d.peak_Nm * Math.sin((Math.PI * (t - t0)) / d.width_s) : 0;
    };
  }
  const f0 = d?.f0_hz ?? 0.5;
  const f1 = d?.f1_hz ?? 200;
  const k = (f1 - f0) / duration;
  return (t) => (d?.amplitude_Nm ?? 2) * Math.sin(2 * Math.PI * (f0 * t + 0.5 * k * t * t));
}

/** Samples of one run as {period_s, channels: {name: Float64Array}} (period 125 us). */
export function simulate(plan, profile) {
  const p = profile.plant;
  const Ts = profile.period_s;
  const r = rng(plan.seed ?? 1);
  const duration = Math.min(plan.duration_s ?? 2, 8);
  const n = Math.round(duration / Ts);
  const names = ['theta_m_rad', 'omega_m_rad_s', 'iq_A', 'tau_s_Nm', 'a_l_rad_s2', 'theta_l_rad',
    'omega_l_rad_s', 'tau_d_Nm', 'iq_ref_A'];
  const ch = Object.fromEntries(names.map((k) => [k, new Float64Array(n)]));
  const c = compensation(plan.controller?.type || 'none');
  const type = plan.type;

  let thm = 0; let wm = 0; let thl = 0; let wl = 0; let iqRef = 0;
  const tauD = type === 'backdrive' ? disturbance(plan.disturbance, duration)
    : type === 'frf' ? disturbance({ shape: 'chirp', amplitude_Nm: plan.amplitude ?? 1,
      f0_hz: (plan.w_min_rad_s ?? 1) / (2 * Math.PI), f1_hz: Math.min(200, (plan.w_max_rad_s ?? 3000) / (2 * Math.PI)) }, duration)
      : () => 0;
  const stepAmp = plan.step?.amplitude ?? 5;
  const tStep = plan.step?.t_step_s ?? 0.1;
  const Ke = plan.Ke_Nm_rad ?? 2592;
  const gap = plan.gap_rad ?? 0.05;
  const vApproach = plan.approach_velocity_rad_s ?? 0.5;
  let integ = 0;

  for (let i = 0; i < n; i++) {
    const t = i * Ts;
    const tauS = p.Ks_Nm_rad * (thm / p.Rg - thl) + DS_NMS_RAD * (wm / p.Rg - wl);
    let tauEnv = 0;
    if (type === 'contact' || type === 'ke_sweep') {
      if (thl > gap) tauEnv = -Ke * (thl - gap);
    }
    const td = tauD(t) + tauEnv;
    // Controllers, crudely: torque following for step, velocity for contact, inertia
    // compensation (feeding back τs) for the back-drivability family.
    if (type === 'step') {
      const ref = t >= tStep ? stepAmp : 0;
      const e = ref - tauS;
      integ += e * Ts;
      iqRef = (0.4 * e + 60 * integ) / (p.Kt_Nm_A * p.Rg) * 10;
    } else if (type === 'contact' || type === 'ke_sweep') {
      const e = vApproach * (thl < gap ? 1 : 0) - wl;
      integ += e * Ts;
      iqRef = (3 * e + 20 * integ) / (p.Kt_Nm_A * p.Rg) * 5 - (c * tauS) / (p.Rg * p.Kt_Nm_A);
    } else {
      iqRef = -(c * tauS) / (p.Rg * p.Kt_Nm_A);
    }
    iqRef = Math.max(-profile.limits.current_A, Math.min(profile.limits.current_A, iqRef));
    const iq = iqRef;
    const am = (p.Kt_Nm_A * iq - p.Dm_Nms_rad * wm - tauS / p.Rg) / p.Jm_kgm2;
    const al = (tauS + td) / p.Jl_kgm2;
    wm += am * Ts; thm += wm * Ts;
    wl += al * Ts; thl += wl * Ts;
    ch.theta_m_rad[i] = thm;
    ch.omega_m_rad_s[i] = wm;
    ch.iq_A[i] = iq + 0.01 * r.normal();
    ch.iq_ref_A[i] = iqRef;
    ch.tau_s_Nm[i] = tauS + 0.02 * r.normal();
    ch.a_l_rad_s2[i] = al + 0.5 * r.normal();
    ch.theta_l_rad[i] = thl;
    ch.omega_l_rad_s[i] = wl + 0.002 * r.normal();
    ch.tau_d_Nm[i] = td + 0.01 * r.normal();
  }
  return { period_s: Ts, channels: ch, n };
}

const rms = (a) => Math.sqrt(a.reduce((s, v) => s + v * v, 0) / Math.max(1, a.length));

/** Metrics in the API.md naming, from the simulated samples (and FRF where there is one). */
export function metricsOf(plan, sim, frf) {
  const ch = sim.channels;
  const peakAbs = (a) => a.reduce((m, v) => Math.max(m, Math.abs(v)), 0);
  if (plan.type === 'step') {
    const a = plan.step?.amplitude ?? 5;
    const tStep = plan.step?.t_step_s ?? 0.1;
    const i0 = Math.round(tStep / sim.period_s);
    const y = Array.from(ch.tau_s_Nm.subarray(i0));
    const t10 = y.findIndex((v) => v >= 0.1 * a);
    const t90 = y.findIndex((v) => v >= 0.9 * a);
    const peak = Math.max(...y);
    let settle = y.length - 1;
    while (settle > 0 && Math.abs(y[settle] - a) < 0.02 * Math.abs(a)) settle--;
    const tail = y.slice(-200);
    return {
      type: 'step',
      rise_time_s: t10 >= 0 && t90 >= 0 ? (t90 - t10) * sim.period_s : null,
      overshoot_pct: Math.max(0, ((peak - a) / a) * 100),
      settling_time_s: settle * sim.period_s,
      steady_state_error: a - tail.reduce((s, v) => s + v, 0) / tail.length,
      peak_tau_s_Nm: peakAbs(y),
      stable: true,
    };
  }
  if (plan.type === 'backdrive' || plan.type === 'frf') {
    const low = frf.measured.mag_db.slice(0, 20);
    const tail = Array.from(ch.tau_s_Nm.subarray(Math.floor(sim.n * 0.8)));
    const mean = tail.reduce((s, v) => s + v, 0) / tail.length;
    return {
      type: plan.type,
      gbf_low_db: low.reduce((s, v) => s + v, 0) / low.length,
      gbf_ideal_db: frf.ideal_mag_db,
      resonance_peak_db: Math.max(...frf.measured.mag_db) - frf.ideal_mag_db,
      residual_vib_rms: rms(tail.map((v) => v - mean)),
      residual_vib_freq_hz: frf.identified.omega_r_rad_s / (2 * Math.PI),
      impact_torque_Nm: peakAbs(ch.tau_s_Nm),
    };
  }
  return {
    type: plan.type,
    peak_tau_s_Nm: peakAbs(ch.tau_s_Nm),
    peak_omega_l_rad_s: peakAbs(ch.omega_l_rad_s),
    peak_iq_A: peakAbs(ch.iq_A),
    stable: true,
  };
}

/** The `jointrig design --json` object, with made-up but consistent gains. */
export function design(profileName, controller, poles = [], options = {}) {
  const prof = PROFILES[profileName];
  if (!prof) return null;
  const p = prof.plant;
  const Jr = p.Jm_kgm2 * p.Rg ** 2;
  const omegaA = Math.sqrt(p.Ks_Nm_rad / p.Jl_kgm2);
  const omegaR = Math.sqrt(p.Ks_Nm_rad * (1 / p.Jl_kgm2 + 1 / Jr));
  const pole = poles[0] ?? options.pole_rad_s ?? 200;
  const gains = controller === 'none' ? {} : {
    g_dm_rad_s: options.g_dm_rad_s ?? 628,
    K_p: (3 * pole * pole * Jr) / p.Ks_Nm_rad,
    K_i: (pole ** 3 * Jr) / p.Ks_Nm_rad,
    K_d: (3 * pole * Jr) / p.Ks_Nm_rad / 100,
    beta: 0.5 + 0.05 * controller.length,
  };
  return {
    controller, profile: prof.name,
    reference: controller === 'velocity_pi' ? 'load velocity ω_l^ref [rad/s]' : 'torsion torque τ_s^ref [N·m]',
    gains,
    Ken_Nm_rad: p.Ke_Nm_rad,
    frequencies: {
      omega_a_rad_s: omegaA,
      omega_r_rad_s: omegaR,
      omega_ae_rad_s: Math.sqrt(p.Ke_Nm_rad / p.Jl_kgm2),
      omega_re_rad_s: Math.sqrt((p.Ks_Nm_rad + p.Ke_Nm_rad) / p.Jl_kgm2),
    },
    units: Object.fromEntries([...Object.keys(gains).map((k) => [k, k.endsWith('_rad_s') ? 'rad/s' : '-']),
      ...['omega_a_rad_s', 'omega_r_rad_s', 'omega_ae_rad_s', 'omega_re_rad_s'].map((k) => [k, 'rad/s'])]),
    notes: {},
  };
}

/** A made-up open loop L(jw) = k g^2 / (jw (jw + g)(jw/w_r + 1)), its gain k growing with the
 *  environment's stiffness ratio (so that a stiff environment erodes the margins, as in Table 2.1). */
function openLoop(plant, controller, keRatio) {
  const wr = Math.sqrt(plant.Ks_Nm_rad * (1 / plant.Jl_kgm2 + 1 / (plant.Jm_kgm2 * plant.Rg ** 2)));
  const k = (0.3 + 0.4 * compensation(controller)) * (1 + 0.3 * keRatio);
  const g = 300;
  return (w) => {
    const s = [0, w];
    const den = cx.mul(cx.mul(s, cx.add(s, [g, 0])), cx.add(cx.mul(s, [1 / wr, 0]), [1, 0]));
    return cx.div([k * g * g, 0], den);
  };
}

/** The open loop's curve at w, in the shape of the daemon's bode document. */
export function loopCurve(plant, controller, keRatio, w) {
  const L = openLoop(plant, controller, keRatio);
  const h = w.map((x) => L(x));
  return { ke_ratio: keRatio, order: 3, omega_rad_s: w, magnitude_dB: h.map(db), phase_deg: unwrap(h.map(deg)) };
}

/** One result of the daemon's margins document for the made-up loop. */
export function loopMargins(plant, controller, keRatio) {
  const L = openLoop(plant, controller, keRatio);
  const w = logspace(0.1, 1e5, 4000);
  const gc = [];
  const pc = [];
  for (let i = 1; i < w.length; i++) {
    const a = L(w[i - 1]);
    const b = L(w[i]);
    if ((db(a) >= 0) !== (db(b) >= 0)) gc.push({ omega_rad_s: w[i], phase_margin_deg: 180 + deg(b) });
    if (a[1] * b[1] < 0 && b[0] < 0) pc.push({ omega_rad_s: w[i], gain_margin_dB: -db(b) });
  }
  const smallest = (list, key) => (list.length ? list.reduce((m, c) => (Math.abs(c[key]) < Math.abs(m[key]) ? c : m))[key] : null);
  const gm = pc[0] ?? null;
  const pm = gc[0] ?? null;
  const stable = (gm === null || gm.gain_margin_dB > 0) && (pm === null || pm.phase_margin_deg > 0);
  return {
    ke_ratio: keRatio, closed_loop_stable: stable, closed_loop: stable ? 'stable' : 'unstable',
    phase_crossovers: pc, gain_crossovers: gc,
    gain_margin_dB: gm?.gain_margin_dB ?? null, gain_margin_omega_rad_s: gm?.omega_rad_s ?? null,
    phase_margin_deg: pm?.phase_margin_deg ?? null, phase_margin_omega_rad_s: pm?.omega_rad_s ?? null,
    smallest_gain_margin_dB: smallest(pc, 'gain_margin_dB'), smallest_phase_margin_deg: smallest(gc, 'phase_margin_deg'),
  };
}
