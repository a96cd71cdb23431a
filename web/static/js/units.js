// Units from the API's key suffixes (API.md: "a key's suffix states its unit"), and number formatting.

// Longest suffix first: "_rad_s2" must win over "_s2"/"_s", "_Nm_rad" over "_rad".
const SUFFIXES = [
  ['_Nms_rad', 'N·m·s/rad'],
  ['_Nm_rad', 'N·m/rad'],
  ['_Nm_A', 'N·m/A'],
  ['_rad_s2', 'rad/s²'],
  ['_rad_s', 'rad/s'],
  ['_kgm2', 'kg·m²'],
  ['_Nm', 'N·m'],
  ['_rad', 'rad'],
  ['_deg', '°'],
  ['_db', 'dB'],
  ['_dB', 'dB'],
  ['_pct', '%'],
  ['_hz', 'Hz'],
  ['_Hz', 'Hz'],
  ['_us', 'µs'],
  ['_ms', 'ms'],
  ['_s', 's'],
  ['_A', 'A'],
  ['_V', 'V'],
];

/** Unit string for a key like "tau_s_Nm" ("N·m"), or "" when the suffix states none. */
export function unitOf(key) {
  for (const [suffix, unit] of SUFFIXES) {
    if (key.endsWith(suffix) && key.length > suffix.length) return unit;
  }
  return '';
}

/** The key without its unit suffix: "tau_s_Nm" -> "tau_s". */
export function stemOf(key) {
  for (const [suffix] of SUFFIXES) {
    if (key.endsWith(suffix) && key.length > suffix.length) return key.slice(0, -suffix.length);
  }
  return key;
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
export function labelOf(key) {
  const u = unitOf(key);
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
