/*
 * spotdog on-board controller: estimator, linear policy, trot generator and five-bar IK
 * of the Spot Dog quadruped, as trained by spotdog. C99, no heap, libm only.
 *
 * Call spotdog_init() once with a first sensor sample taken at rest, then
 * spotdog_step() once per physics tick (every SPOTDOG_DT_S seconds, 250 Hz by default)
 * with the sample read since the last command; each call writes the servo command for
 * the next tick. The controller stands for SPOTDOG_SETTLE_TICKS ticks while its filters
 * converge, then trots; the policy runs every SPOTDOG_SUBSTEPS ticks.
 *
 * Steering is optional: spotdog_command_velocity() (a forward speed and a yaw rate) or
 * spotdog_command_heading() (a speed and a heading to turn to and hold) at any time; the
 * controller takes the command at its next control period and sets the left and right
 * strides from it (skid steering: the legs are planar). Without a command it trots with
 * the gait's own strides.
 *
 * Build options (preprocessor):
 *   SPOTDOG_FLOAT               compute in float instead of double
 *   SPOTDOG_CONTACTS_FROM_GAIT  1: ignore the sample's foot contacts and take the gait's
 *                               stance phase instead (for a robot without foot switches)
 *
 * Frames: trunk x forward, y left, z up. Each leg's servo angles are in its own plane:
 * from the leg's +x (forward) towards +z (up), radians. Legs FL, FR, RL, RR; servos in
 * the order FL θ1, FL θ2, FR θ1, FR θ2, RL θ1, RL θ2, RR θ1, RR θ2 (θ1 the rear hip
 * servo A, θ2 the front one F).
 */
#ifndef SPOTDOG_H
#define SPOTDOG_H

#include "spotdog_params.h"

#ifdef SPOTDOG_FLOAT
typedef float spotdog_real;
#else
typedef double spotdog_real;
#endif

#ifndef SPOTDOG_CONTACTS_FROM_GAIT
#define SPOTDOG_CONTACTS_FROM_GAIT 0
#endif

#define SPOTDOG_LEGS 4
#define SPOTDOG_SERVOS 8
/* SPOTDOG_OBS_DIM (11: the paper's observation; 15: with the cross-slope components; 19:
   and the steering command's; 21: and the turn's; 23: and the steepness past 8.5 deg)
   comes from spotdog_params.h, with the policy. */
#define SPOTDOG_ACTION_DIM 12

/* What the sensors read once per tick. */
typedef struct {
    spotdog_real gyro_rad_s[3];  /* angular rate, trunk frame */
    spotdog_real accel_mps2[3];  /* specific force, trunk frame: +g along z at rest, level */
    spotdog_real servo_rad[SPOTDOG_SERVOS]; /* encoder (or commanded) servo angles */
    int contact[SPOTDOG_LEGS];   /* foot switches FL FR RL RR: nonzero = on the ground */
} spotdog_sample;

/* What to send to the servos for the next tick. */
typedef struct {
    spotdog_real servo_rad[SPOTDOG_SERVOS]; /* target angles */
    spotdog_real pulse_us[SPOTDOG_SERVOS];  /* the same through the calibration table */
} spotdog_command;

/* The controller's whole state (allocate it statically; no field is for the caller). */
typedef struct {
    spotdog_real q[4];           /* attitude quaternion i, j, k, w */
    spotdog_real integral[3];    /* Mahony integral term */
    int have_diagonal[2];        /* slope estimator: diagonals seen */
    spotdog_real diagonal[2][3];
    spotdog_real slope_roll_rad, slope_pitch_rad;
    int slope_initialised;
    int have_prev_feet;          /* leg odometry */
    spotdog_real prev_feet[SPOTDOG_LEGS][3];
    int prev_contact[SPOTDOG_LEGS];
    spotdog_real velocity[3];
    spotdog_real elapsed_s;      /* trot generator */
    spotdog_real phase;
    spotdog_real current[SPOTDOG_ACTION_DIM];
    spotdog_real target[SPOTDOG_ACTION_DIM];
    spotdog_real history[3][3];  /* roll, pitch, yaw at t-2, t-1, t */
    unsigned long ticks;
    spotdog_real servo_rad[SPOTDOG_SERVOS];
    int steer_mode;              /* steering: 0 off, 1 speed and yaw rate, 2 heading hold */
    spotdog_real steer_speed_mps, steer_arg; /* the command; steer_arg: yaw rate (rad/s) or heading (rad) */
    int have_reference;
    spotdog_real reference_yaw_rad;  /* the heading the robot should have now */
    spotdog_real speed_filt_mps, speed_int_mps, heading_int_rad_s;
    spotdog_real commanded_speed_mps, commanded_yaw_rate_rad_s;
    spotdog_real step_nominal_m[SPOTDOG_LEGS];
    spotdog_real command_obs[2];     /* the command components the policy read last */
} spotdog_state;

/* Levels the attitude filter on `first` (the robot at rest) and writes the standing pose
 * into `out`. */
void spotdog_init(spotdog_state *s, const spotdog_sample *first, spotdog_command *out);

/* One tick: updates the estimate with `in` (read after the last command ran), runs the
 * policy at the start of a control period, advances the trot and writes the next command. */
void spotdog_step(spotdog_state *s, const spotdog_sample *in, spotdog_command *out);

/* Steer by a forward speed (m/s; negative walks backwards) and a yaw rate (rad/s, left +),
 * clipped to the robot's limits (SPOTDOG_STEER_*). Returns 0 and changes nothing when a
 * value is not finite. The steering's integrals carry over from one command to the next. */
int spotdog_command_velocity(spotdog_state *s, spotdog_real speed_mps, spotdog_real yaw_rate_rad_s);

/* Steer by a forward speed (m/s) and a heading to turn to and hold (rad, the estimated yaw:
 * from the direction the robot faced at spotdog_init, left +). Returns 0 and changes
 * nothing when a value is not finite. */
int spotdog_command_heading(spotdog_state *s, spotdog_real speed_mps, spotdog_real heading_rad);

/* Stop steering: the gait's own strides from the next control period on. */
void spotdog_command_off(spotdog_state *s);

/* 1 while steered, with the forward speed (m/s) and the yaw rate (rad/s; under heading
 * hold, what the hold asked) of the last control period; 0 otherwise. */
int spotdog_commanded(const spotdog_state *s, spotdog_real *speed_mps, spotdog_real *yaw_rate_rad_s);

/* The observation the policy saw last (roll, pitch, yaw at t-2, t-1, t; slope roll, pitch;
   with 15 components, the cross-slope ones after them; with 17, the command's last). */
void spotdog_observation(const spotdog_state *s, spotdog_real obs[SPOTDOG_OBS_DIM]);

/* The estimated attitude (roll, pitch, yaw; rad) and support-plane slope (roll, pitch). */
void spotdog_attitude(const spotdog_state *s, spotdog_real rpy[3]);
void spotdog_slope(const spotdog_state *s, spotdog_real roll_pitch[2]);

#endif
