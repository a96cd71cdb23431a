// Units from the API's key suffixes (API.md: "a key's suffix states its unit"), and number formatting.

// Longest suffix first: "_rad_s2" must win over "_s2"/"_s", "_A_s_rad" over "_rad", "_1_s"
// over "_s". One table for every key of the API (metrics, gains, channels, timing).
const SUFFIXES = [
  ['_kgm2_inv', '1/(kg·m²)'],
  ['_per_kgm2', '1/(kg·m²)'],
  ['_Nms_rad', 'N·m·s/rad'],
  ['_A_s_rad', 'A·s/rad'],
  ['_Nm_rad', 'N·m/rad'],
  ['_rad_s2', 'rad/s²'],
  ['_A_rad', 'A/rad'],
  ['_rad_s', 'rad/s'],
  ['_Nm_A', 'N·m/A'],
  ['_kgm2', 'kg·m²'],
  ['_per_s', '1/s'],
  ['_1_s', '1/s'],
  ['_pct', '%'],
  ['_deg', '°'],
  ['_rad', 'rad'],
  ['_Nm', 'N·m'],
  ['_db', 'dB'],
  ['_dB', 'dB'],
  ['_hz', 'Hz'],
  ['_Hz', 'Hz'],
  ['_us', 'µs'],
  ['_ms', 'ms'],
  ['_s', 's'],
  ['_A', 'A'],
  ['_V', 'V'],
];

const SUPERSCRIPT = { '-': '⁻', 0: '⁰', 1: '¹', 2: '²', 3: '³', 4: '⁴', 5: '⁵', 6: '⁶', 7: '⁷', 8: '⁸', 9: '⁹' };

// Keys that end like a unit but are symbols: tau_s is the torsion torque, f_s a sample rate.
const SYMBOL_KEYS = new Set(['tau_s', 'f_s', 'zeta_s']);

/** The suffix entry of `key`, or null. */
function suffixOf(key) {
  if (typeof key !== 'string' || SYMBOL_KEYS.has(key)) return null;
  for (const entry of SUFFIXES) {
    if (key.endsWith(entry[0]) && key.length > entry[0].length) return entry;
  }
  return null;
}

/**
 * The unit of a key: `units[key]` when a document gives it (the design document's "units",
 * "-" meaning dimensionless), else from the key's suffix ("tau_s_Nm" -> "N·m",
 * "growth_rate_1_s" -> "1/s", "Kps_A_s_rad" -> "A·s/rad"); "" when dimensionless or unknown.
 */
export function unitOf(key, units) {
  const given = units && typeof units === 'object' ? units[key] : undefined;
  if (typeof given === 'string') return given === '-' ? '' : given.replace(/ /g, '·').replace(/\^(-?\d)/g, (_m, d) => [...d].map((c) => SUPERSCRIPT[c]).join(''));
  return suffixOf(key)?.[1] ?? '';
}

/** The key without its unit suffix: "tau_s_Nm" -> "tau_s". */
export function stemOf(key) {
  const e = suffixOf(key);
  return e ? key.slice(0, -e[0].length) : key;
}

/** "1st", "2nd", "3rd", "4th", "11th", "21st": for "every 2nd sample". */
export function ordinal(n) {
  const k = Math.abs(Math.trunc(n));
  const t = k % 100;
  const suffix = t >= 11 && t <= 13 ? 'th' : ['th', 'st', 'nd', 'rd'][k % 10] || 'th';
  return `${k}${suffix}`;
}

// Names a lab engineer reads faster than the raw keys (symbols as in the dissertation).
const NAMES = {
  tau_s: 'Torsion torque τs',
  tau_d: 'Disturbance torque τd',
  tau_d_cmd: 'Disturbance command τd*',
  omega_l: 'Load velocity ωl',
  omega_m: 'Motor velocity ωm',
  theta_l: 'Load angle θl',
  theta_m: 'Motor angle θm',
  a_l: 'Load acceleration al',
  iq: 'Motor current iq',
  iq_ref: 'Current reference iq*',
  t: 'Time t',
  w: 'Angular frequency ω',
  // metrics
  gbf_low: 'GBF at low frequency',
  gbf_ideal: 'GBF of the ideal 1/J_ln',
  resonance_peak: 'Resonance peak above ideal',
  residual_vib_rms: 'Residual vibration (RMS)',
  residual_vib_freq: 'Residual vibration frequency',
  impact_torque: 'Impact torque',
  rise_time: 'Rise time (10–90 %)',
  overshoot: 'Overshoot',
  settling_time: 'Settling time (2 %)',
  steady_state_error: 'Steady-state error',
  peak_tau_s: 'Peak torsion torque τs',
  peak_omega_l: 'Peak load velocity ωl',
  peak_iq: 'Peak motor current iq',
  stable: 'Stable',
  growth_rate: 'Growth rate of the τs oscillation',
  oscillation_frequency: 'Oscillation frequency',
  peak_torsion_torque: 'Peak torsion torque τs',
  final_value: 'Final value',
  initial: 'Initial value',
  target: 'Target',
  gbf_low_kgm2_inv: 'GBF at low frequency',
  residual_rms: 'Residual acceleration (RMS)',
  noise_rms: 'Noise (RMS)',
  residual_vibration_rms: 'Residual vibration (RMS)',
  residual_frequency: 'Residual vibration frequency',
  resonance_frequency: 'Resonance frequency',
  omega_a_nominal: 'Nominal antiresonance ωa',
  mean_coherence: 'Mean coherence γ²',
  Jm: 'Motor inertia Jm',
  Jl: 'Load inertia Jl',
  Ks: 'Torsional stiffness Ks',
  zeta_zero: 'Damping ratio of the zeros ζz',
  zeta_pole: 'Damping ratio of the poles ζp',
  contacts: 'Contacts',
  bounces: 'Bounces',
  first_contact: 'First contact',
  approach_velocity: 'Approach velocity',
  impact_external_torque: 'Impact external torque',
  time_to_rest: 'Time to rest',
  final_velocity: 'Final velocity',
  at_rest: 'At rest',
  rebound_velocity: 'Rebound velocity',
  restitution: 'Restitution coefficient',
  final_distance: 'Final distance to the wall',
  all_stable: 'All points stable',
  Ke: 'Environment stiffness Ke',
  Ken: 'Nominal environment stiffness Ken',
  // analysis
  omega_a: 'Antiresonance ωa',
  omega_r: 'Resonance ωr',
  omega_ae: 'Antiresonance with environment ωae',
  omega_re: 'Resonance with environment ωre',
  omega_re_errc: 'Resonance with ERRC ωre^ERRC',
  H_r: 'Resonance ratio Hr',
  gain_margin: 'Gain margin',
  phase_margin: 'Phase margin',
  gain_crossover: 'Gain crossover ωgc',
  phase_crossover: 'Phase crossover ωpc',
};

/** Human label without unit: "tau_s_Nm" -> "Torsion torque τs"; unknown keys are de-underscored. */
export function nameOf(key) {
  const stem = stemOf(key);
  if (NAMES[stem]) return NAMES[stem];
  const s = stem.replace(/_/g, ' ');
  return s.charAt(0).toUpperCase() + s.slice(1);
}

/** "Torsion torque τs [N·m]"; a key without unit gets no brackets. */
export function labelOf(key, units) {
  const u = unitOf(key, units);
  return u ? `${nameOf(key)} [${u}]` : nameOf(key);
}

/** A number for a table: 4 significant digits, exponent for very small or large magnitudes. */
export function fmt(v, digits = 4) {
  if (v === null || v === undefined) return '—';
  if (typeof v === 'boolean') return v ? 'yes' : 'no';
  if (typeof v !== 'number') return String(v);
  if (!Number.isFinite(v)) return String(v);
  if (Number.isInteger(v) && Math.abs(v) < 1e9) return String(v);
  const a = Math.abs(v);
  if (a !== 0 && (a < 1e-3 || a >= 1e6)) return v.toExponential(digits - 1);
  return String(Number(v.toPrecision(digits)));
}

/** ISO time as local "YYYY-MM-DD HH:MM:SS", or "—". */
export function fmtTime(iso) {
  if (!iso) return '—';
  const d = new Date(iso);
  if (Number.isNaN(d.getTime())) return String(iso);
  const p = (n) => String(n).padStart(2, '0');
  return `${d.getFullYear()}-${p(d.getMonth() + 1)}-${p(d.getDate())} ` +
    `${p(d.getHours())}:${p(d.getMinutes())}:${p(d.getSeconds())}`;
}

const SYMBOLS = { tau_s: 'τs', tau_d: 'τd', tau_d_cmd: 'τd*', omega_l: 'ωl', omega_m: 'ωm', theta_l: 'θl', theta_m: 'θm', a_l: 'al', iq: 'iq', iq_ref: 'iq*' };

/** The signal's symbol: "a_l_rad_s2" -> "al"; unknown keys are returned as they are. */
export function symbolOf(key) {
  return SYMBOLS[stemOf(key)] ?? key;
}

/** " re 1 (rad/s²)/(N·m)": the reference of a response's dB values, "" when units are unknown. */
export function responseUnit(input, output) {
  const ui = unitOf(input || '');
  const uo = unitOf(output || '');
  return ui && uo ? ` re 1 (${uo})/(${ui})` : '';
}

/** "|al/τd| [dB]": an axis label short enough for a plot's height; responseUnit() says re what. */
export function responseLabel(input, output) {
  return `|${symbolOf(output || 'y')}/${symbolOf(input || 'u')}| [dB]`;
}
