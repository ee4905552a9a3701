# A long trial: one minute at 1 kHz (N = 60000 samples), the report's arm and LQG otherwise.
# The lifted ILC would need 60000 x 60000 matrices (29 GB each); the Riccati solver needs
# O(N) memory and about 10 ms per update. Every key is validated; see
# common/config/experiment_config.hpp for the full list, deploy/config/paper.yaml for comments.

# Flexible-joint model (report Table 1; Jm and r from the data sheet). SI units.
model:        {Ja: 0.0991, k: 35.1, b: 0.0924, f: 0.0713, ktau: 0.122, Jm: 0.0021, r: 5}
sample_time:  0.001          # T [s]
# S-curve arm-angle reference: at rest, +a for accel_time, -a for accel_time, at rest.
reference:    {final_angle: 1.5, rest_before: 5.0, accel_time: 20.0, duration: 60.0}
# LQG on the motor angle: diagonal state weight Q, input weight R, noise standard deviations.
lqg:          {Q: [0, 0, 10, 0], R: 1, process_noise: {motor_input: 0.1, arm_torque: 0.1},
               measurement_noise: 0.001, observer_sees_ilc: false}
# Quadratic-criterion ILC (eqs. 16-20), solved by the Riccati recursion; the error is weighted
# over the motion and the settling after it (5 s .. 55 s), not over the rest before and after.
ilc:          {lambda: 0.0023713737, rho: 0.00023713737, iterations: 20, solver: riccati,
               we: [{from: 5.0, to: 55.0, value: 1.0}]}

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

controller:   {u_max: 10.0, stale_timeout: 0.1}

# The identification experiment that precedes the learning trials (report §3; tools/lab run,
# tools/lab identify): a PRBS of +-amplitude [V] switching with change_probability per sample,
# for duration [s] (a multiple of sample_time), open_loop (u = PRBS, as in the report) or
# closed_loop (u = PRBS - kp theta_m, kp [V/rad]); then the grey-box estimate of Ja, k, b, f,
# ktau from model x initial_guess_scale, focus prediction (Kalman gain estimated too) or
# simulation (output error). 60 s at 1 kHz: a record holds at most 65535 samples.
identification: {duration: 60, amplitude: 1.0, change_probability: 0.3, seed: 1,
                 mode: open_loop, kp: 1.0, focus: prediction, initial_guess_scale: 1.5}
