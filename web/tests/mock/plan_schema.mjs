// The plan schema the dev mock serves at /api/v1/plan-schema: a oneOf over the experiment types,
// written in the API.md subset. The daemon owns the real one; this one exercises every construct
// the dashboard's form generator supports (nested objects, a nested oneOf, enums, bounded
// numbers, number arrays, a number map).

export const CONTROLLERS = ['none', 'dob', 'ltc_dob', 'rrc_ltc', 'ttc_mnc', 'ttc_pid', 'errc_ltc',
  'force_impulse', 'force_impulse_ltc', 'velocity_pi'];

const common = {
  name: { type: 'string', title: 'Name', description: 'Free text shown in the results list', default: '' },
  profile: { type: 'string', title: 'Rig profile', description: 'Builtin profile name (default, printed) or TOML path', default: 'default' },
  mode: { type: 'string', title: 'Pacing', enum: ['paced', 'fast'], default: 'paced',
    description: 'paced: real time; fast: as fast as possible (simulated rig only, same samples)' },
  seed: { type: 'integer', title: 'Seed', minimum: 0, default: 1, description: 'Noise seed; the same plan and seed give bit-identical samples' },
  controller: {
    type: 'object', title: 'Controller', required: ['type'], additionalProperties: false,
    description: 'Controller under test; gains are designed from the profile before the run',
    properties: {
      type: { type: 'string', title: 'Controller type', enum: CONTROLLERS, default: 'none' },
      poles_rad_s: { type: 'array', title: 'Closed-loop poles [rad/s]', items: { type: 'number', exclusiveMinimum: 0 },
        description: 'For pole-placement designs; empty: the design default', default: [] },
      options: { type: 'object', title: 'Design options', additionalProperties: { type: 'number' }, default: {},
        description: 'SI values named with their unit, e.g. g_dm_rad_s = 628' },
    },
  },
};

const duration = (def, max) => ({ type: 'number', title: 'Duration [s]', exclusiveMinimum: 0, maximum: max, default: def });

const typeProp = (t) => ({ type: 'string', enum: [t], default: t });

export const planSchema = {
  $schema: 'https://json-schema.org/draft/2020-12/schema',
  title: 'Experiment plan',
  description: 'One experiment on the rig; validated by the daemon before it is queued',
  type: 'object',
  oneOf: [
    {
      title: 'step', description: 'Step of the controller reference; rise, overshoot, settling',
      type: 'object', required: ['type', 'controller', 'step'], additionalProperties: false,
      properties: {
        type: typeProp('step'), ...common,
        step: {
          type: 'object', title: 'Step', required: ['amplitude'], additionalProperties: false,
          properties: {
            amplitude: { type: 'number', title: 'Amplitude [unit of the controller reference]', default: 5,
              description: 'N·m for torque controllers, rad/s for velocity_pi' },
            t_step_s: { type: 'number', title: 'Step time [s]', minimum: 0, default: 0.1 },
          },
        },
        duration_s: duration(1.0, 30),
      },
    },
    {
      title: 'backdrive', description: 'Disturbance actuator pushes the load; back-drivability (GBF), residual vibration',
      type: 'object', required: ['type', 'controller', 'disturbance'], additionalProperties: false,
      properties: {
        type: typeProp('backdrive'), ...common,
        disturbance: {
          title: 'Disturbance torque', description: 'Shape of the disturbance actuator torque τd',
          oneOf: [
            { title: 'chirp', type: 'object', required: ['shape', 'amplitude_Nm', 'f0_hz', 'f1_hz'], additionalProperties: false,
              properties: {
                shape: typeProp('chirp'),
                amplitude_Nm: { type: 'number', title: 'Amplitude [N·m]', exclusiveMinimum: 0, maximum: 20, default: 2 },
                f0_hz: { type: 'number', title: 'Start frequency [Hz]', exclusiveMinimum: 0, default: 0.5 },
                f1_hz: { type: 'number', title: 'End frequency [Hz]', exclusiveMinimum: 0, maximum: 1000, default: 200 },
              } },
            { title: 'sine', type: 'object', required: ['shape', 'amplitude_Nm', 'freq_hz'], additionalProperties: false,
              properties: {
                shape: typeProp('sine'),
                amplitude_Nm: { type: 'number', title: 'Amplitude [N·m]', exclusiveMinimum: 0, maximum: 20, default: 2 },
                freq_hz: { type: 'number', title: 'Frequency [Hz]', exclusiveMinimum: 0, maximum: 1000, default: 5 },
              } },
            { title: 'impulse', type: 'object', required: ['shape', 'peak_Nm', 'width_s'], additionalProperties: false,
              properties: {
                shape: typeProp('impulse'),
                peak_Nm: { type: 'number', title: 'Peak [N·m]', exclusiveMinimum: 0, maximum: 20, default: 10 },
                width_s: { type: 'number', title: 'Width [s]', exclusiveMinimum: 0, maximum: 1, default: 0.01 },
              } },
          ],
        },
        duration_s: duration(2.0, 60),
      },
    },
    {
      title: 'frf', description: 'Frequency response between two signals (H1 estimate, coherence)',
      type: 'object', required: ['type', 'controller', 'input', 'output'], additionalProperties: false,
      properties: {
        type: typeProp('frf'), ...common,
        input: { type: 'string', title: 'Input signal', enum: ['tau_d_Nm', 'iq_ref_A'], default: 'tau_d_Nm' },
        output: { type: 'string', title: 'Output signal', enum: ['a_l_rad_s2', 'tau_s_Nm', 'omega_l_rad_s', 'omega_m_rad_s'], default: 'a_l_rad_s2' },
        amplitude: { type: 'number', title: 'Excitation amplitude [unit of the input]', exclusiveMinimum: 0, default: 1 },
        w_min_rad_s: { type: 'number', title: 'Lowest frequency [rad/s]', exclusiveMinimum: 0, default: 1 },
        w_max_rad_s: { type: 'number', title: 'Highest frequency [rad/s]', exclusiveMinimum: 0, maximum: 25000, default: 3000 },
        averages: { type: 'integer', title: 'Averages', minimum: 1, maximum: 64, default: 4 },
        duration_s: duration(4.0, 120),
      },
    },
    {
      title: 'contact', description: 'Load approaches and touches an environment of stiffness Ke',
      type: 'object', required: ['type', 'controller', 'Ke_Nm_rad'], additionalProperties: false,
      properties: {
        type: typeProp('contact'), ...common,
        Ke_Nm_rad: { type: 'number', title: 'Environment stiffness Ke [N·m/rad]', exclusiveMinimum: 0, maximum: 1e6, default: 2592 },
        gap_rad: { type: 'number', title: 'Gap to the environment [rad]', minimum: 0, maximum: 1, default: 0.05 },
        approach_velocity_rad_s: { type: 'number', title: 'Approach velocity [rad/s]', exclusiveMinimum: 0, maximum: 10, default: 0.5 },
        duration_s: duration(2.0, 30),
      },
    },
    {
      title: 'ke_sweep', description: 'Contact repeated over several environment stiffnesses (stability boundary)',
      type: 'object', required: ['type', 'controller', 'ke_ratios'], additionalProperties: false,
      properties: {
        type: typeProp('ke_sweep'), ...common,
        ke_ratios: { type: 'array', title: 'Ke / Ken ratios [-]', items: { type: 'number', exclusiveMinimum: 0 },
          default: [0.1, 0.5, 1, 2, 5], description: 'Multiples of the nominal stiffness Ken' },
        settle_s: { type: 'number', title: 'Settle time per stiffness [s]', exclusiveMinimum: 0, maximum: 10, default: 0.5 },
      },
    },
  ],
};
