// The analysis prediction of a step run: the closed-loop response that POST /analysis/response
// gives for the run's controller and plant, turned into a step response
// (result_model.js stepFromFrequencyResponse) of the run's reference step, on the run's time grid.

import { post } from './api.js';
import { controllerOf } from './plan.js';
import { stepFromFrequencyResponse } from './result_model.js';

// Recorded channels and the analysis signals they measure (API.md: `plant.<plant output>`).
const ANALYSIS_OUTPUT = {
  tau_s_Nm: 'plant.tau_s_true_Nm',
  omega_l_rad_s: 'plant.omega_l_rad_s',
  theta_l_rad: 'plant.theta_l_rad',
};

/** The request for `e`'s plan, or a reason why there is no linear model of it (a string). */
export function responseRequest(e, output) {
  const plan = e.plan || {};
  const ref = plan.reference;
  if (!ref || ref.type !== 'step') return 'the reference is not a step';
  const out = ANALYSIS_OUTPUT[output];
  if (!out) return `no analysis signal for the output ${output}`;
  const env = plan.rig?.environment || {};
  const req = { controller: controllerOf(plan), output: out, input: 'ref', points: 2000, w_min_rad_s: 0.1 };
  if (e.run?.profile) req.profile = e.run.profile;
  const c = plan.controller;
  if (c && typeof c === 'object') {
    if (c.options && typeof c.options === 'object' && Object.keys(c.options).length) req.options = c.options;
    if (Array.isArray(c.poles_rad_s) && c.poles_rad_s.length) req.poles_rad_s = c.poles_rad_s;
  }
  const mode = env.mode ?? 'none';
  if (mode === 'none') req.free_load = true;
  else if (mode === 'bilateral') {
    const ke = env.Ke_Nm_rad;
    const ken = plan.controller?.options?.Ken_Nm_rad;
    if (typeof ke === 'number' && typeof ken === 'number' && ke > 0 && ken > 0) req.ke_ratios = [ke / ken];
  } else return `a ${mode} environment has no linear model`;
  return req;
}

/**
 * {y: [..] on t, model: str} for a step run; rejects with the reason when there is none.
 * The step is the plan's: amplitude A from start_s on, added to the level before it.
 */
export async function predictStep(e, output, t) {
  const req = responseRequest(e, output);
  if (typeof req === 'string') throw new Error(req);
  const r = await post('/analysis/response', req);
  const res = r?.results?.[0];
  if (!res?.omega_rad_s?.length) throw new Error('the analysis gave no response');
  const ref = e.plan.reference;
  const t0 = Number(ref.start_s ?? 0);
  const amp = Number(ref.amplitude ?? 1);
  const base = Number(e.metrics?.initial ?? 0);
  const rel = t.map((x) => x - t0);
  const s = stepFromFrequencyResponse(res.omega_rad_s, res.magnitude_dB, res.phase_deg, rel);
  const model = `${r.controller}, ${req.free_load ? 'free load' : `K_e/K_en ${res.ke_ratio}`}, ${r.discrete ? 'discrete' : 'continuous'}, ${r.profile} profile`;
  return { y: s.map((v, i) => (rel[i] > 0 ? base + amp * v : base)), model };
}
