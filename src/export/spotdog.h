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
/* SPOTDOG_OBS_DIM (11: the paper's observation; 15: with the cross-slope components)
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
} spotdog_state;

/* Levels the attitude filter on `first` (the robot at rest) and writes the standing pose
 * into `out`. */
void spotdog_init(spotdog_state *s, const spotdog_sample *first, spotdog_command *out);

/* One tick: updates the estimate with `in` (read after the last command ran), runs the
 * policy at the start of a control period, advances the trot and writes the next command. */
void spotdog_step(spotdog_state *s, const spotdog_sample *in, spotdog_command *out);

/* The observation the policy saw last (roll, pitch, yaw at t-2, t-1, t; slope roll, pitch;
   with 15 components, the cross-slope ones after them). */
void spotdog_observation(const spotdog_state *s, spotdog_real obs[SPOTDOG_OBS_DIM]);

/* The estimated attitude (roll, pitch, yaw; rad) and support-plane slope (roll, pitch). */
void spotdog_attitude(const spotdog_state *s, spotdog_real rpy[3]);
void spotdog_slope(const spotdog_state *s, spotdog_real roll_pitch[2]);

#endif
