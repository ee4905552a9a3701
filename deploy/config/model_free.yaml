# The report's experiment (Gunnarsson, Norrlöf, Rahic, Özbek 2003) on the simulated rig, learnt
# by the model_free law (docs/ilc-update.md): the gradient step with Tu^T E(i) measured by an
# adjoint trial after each learning trial, 20 learning iterations in 41 trials. The law uses no
# model (the LQG and the estimate still do); its step is given: beta = 100, below the gradient
# law's 1 / lambda_max = 144.5 of this model (monotone below 289), with room for a model that
# is off. Every key is validated; see common/config/experiment_config.hpp for the full list.

# Flexible-joint model (report Table 1; Jm and r from the data sheet). SI units.
model:        {Ja: 0.0991, k: 35.1, b: 0.0924, f: 0.0713, ktau: 0.122, Jm: 0.0021, r: 5}
sample_time:  0.016          # T [s]
# S-curve arm-angle reference: at rest, +a for accel_time, -a for accel_time, at rest.
reference:    {final_angle: 1.5, rest_before: 0.5, accel_time: 2.0, duration: 6.0}
# LQG on the motor angle: diagonal state weight Q, input weight R, noise standard deviations.
lqg:          {Q: [0, 0, 10, 0], R: 1, process_noise: {motor_input: 0.1, arm_torque: 0.1},
               measurement_noise: 0.001, observer_sees_ilc: false}
# Quadratic-criterion ILC (eqs. 16-20): We = I, Wu = rho I.
ilc:          {lambda: 0.0023713737, rho: 0.00023713737, iterations: 20, law: model_free,
               model_free: {step: 100, probe: 0.5}}

# Arm-angle estimate that drives the ILC: accelerometer (eq. 10), kalman (eq. 8), model,
# or encoder (evaluation only).
estimator:    {kind: accelerometer, R1: 1.0, R2: 0.01}

# The simulated rig: a true plant (defaults to the model above) with a real rig's flaws.
simulator:
  imperfections: true        # false: ideal sensors and actuator, no Coulomb friction
  motor_counts_per_rev: 4096
  arm_counts_per_rev: 4096
  accel_noise_std: 0.05      # [rad/s^2]
  accel_bias: 0.0            # [rad/s^2]
  u_max: 10.0                # actuator saturation [V]
  coulomb_friction: 0.002    # [N m] on the motor
  seed: 1

# Command limits: |u| <= u_max [V], |u(t) - u(t-1)| <= du_max [V per sample] (this
# experiment's largest step is 0.032 V); stale_timeout [s] without sensor data: 0 V.
controller:   {u_max: 10.0, stale_timeout: 0.1, du_max: 5.0}

# The identification experiment that precedes the learning trials (report §3; tools/lab run,
# tools/lab identify): a PRBS of +-amplitude [V] switching with change_probability per sample,
# for duration [s] (a multiple of sample_time), open_loop (u = PRBS, as in the report) or
# closed_loop (u = PRBS - kp theta_m, kp [V/rad]); then the grey-box estimate of Ja, k, b, f,
# ktau from model x initial_guess_scale, focus prediction (Kalman gain estimated too) or
# simulation (output error).
identification: {duration: 100, amplitude: 3.0, change_probability: 0.1, seed: 1,
                 mode: open_loop, kp: 1.0, focus: prediction, initial_guess_scale: 1.5}
