/*
 * Example program for the exported spotdog controller: reads one sensor sample per line
 * from standard input and writes one servo command per line to standard output.
 *
 * A sample line has 18 numbers separated by spaces:
 *   gyro x y z (rad/s)  accel x y z (m/s^2)  8 servo angles (rad)  4 foot contacts (0/1)
 * The first line is the sample taken at rest before the first tick (spotdog_init); every
 * further line is the sample read after a tick (spotdog_step).
 * A command line has 16 numbers: 8 servo target angles (rad), then 8 pulse widths (us);
 * while the controller steers, 18: then the commanded forward speed (m/s) and yaw rate
 * (rad/s) of the last control period.
 * Servo order: FL theta1, FL theta2, FR theta1, FR theta2, RL ..., RR ...; legs FL FR RL RR.
 *
 * After the first line, a line may instead steer (and is answered by no line):
 *   v SPEED RATE      walk at SPEED m/s turning at RATE rad/s (left +)
 *   h SPEED HEADING   walk at SPEED m/s, turn to and hold HEADING rad (from the start, left +)
 *   o                 stop steering: the gait's own strides
 * taken at the controller's next control period.
 *
 * On a robot, replace read_sample() with your IMU, encoder and switch drivers, and the
 * printf with your servo driver (e.g. a PCA9685 at 50-333 Hz), and call spotdog_step()
 * every SPOTDOG_DT_S seconds.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "spotdog.h"

/* Reads a line into buf; 0 at the end of the input. */
static int read_line(FILE *in, char *buf, int size) { return fgets(buf, size, in) != NULL; }

static void parse_sample(const char *buf, spotdog_sample *s, unsigned long line) {
    const char *p = buf;
    char *end;
    double v[18];
    int i;
    for (i = 0; i < 18; i++) {
        v[i] = strtod(p, &end);
        if (end == p) {
            fprintf(stderr, "spotdog_example: line %lu: expected 18 numbers, found %d\n", line, i);
            exit(2);
        }
        p = end;
    }
    for (i = 0; i < 3; i++) {
        s->gyro_rad_s[i] = (spotdog_real)v[i];
        s->accel_mps2[i] = (spotdog_real)v[3 + i];
    }
    for (i = 0; i < SPOTDOG_SERVOS; i++) s->servo_rad[i] = (spotdog_real)v[6 + i];
    for (i = 0; i < SPOTDOG_LEGS; i++) s->contact[i] = v[14 + i] != 0.0;
}

/* A steering line (v, h or o): 1 if `buf` is one (and it was applied), else 0. */
static int steer(spotdog_state *state, const char *buf, unsigned long line) {
    const char *p = buf + strspn(buf, " \t");
    char kind = *p, *end;
    double v[2];
    int i, ok;
    if (kind != 'v' && kind != 'h' && kind != 'o') return 0;
    if (kind == 'o') {
        spotdog_command_off(state);
        return 1;
    }
    p++;
    for (i = 0; i < 2; i++) {
        v[i] = strtod(p, &end);
        if (end == p) {
            fprintf(stderr, "spotdog_example: line %lu: a steering line is `v SPEED RATE` or `h SPEED HEADING` (m/s, rad/s or rad)\n", line);
            exit(2);
        }
        p = end;
    }
    ok = kind == 'v' ? spotdog_command_velocity(state, (spotdog_real)v[0], (spotdog_real)v[1])
                     : spotdog_command_heading(state, (spotdog_real)v[0], (spotdog_real)v[1]);
    if (!ok) {
        fprintf(stderr, "spotdog_example: line %lu: a steering command needs finite numbers\n", line);
        exit(2);
    }
    return 1;
}

static void write_command(const spotdog_state *state, const spotdog_command *c) {
    spotdog_real speed, rate;
    int i;
    for (i = 0; i < SPOTDOG_SERVOS; i++) printf("%.17g ", (double)c->servo_rad[i]);
    for (i = 0; i < SPOTDOG_SERVOS; i++) printf(i + 1 < SPOTDOG_SERVOS ? "%.17g " : "%.17g", (double)c->pulse_us[i]);
    if (spotdog_commanded(state, &speed, &rate)) printf(" %.17g %.17g", (double)speed, (double)rate);
    printf("\n");
    fflush(stdout);
}

int main(void) {
    static spotdog_state state;
    static char buf[4096];
    spotdog_sample sample;
    spotdog_command cmd;
    unsigned long line = 1;
    if (!read_line(stdin, buf, sizeof buf)) return 0;
    parse_sample(buf, &sample, line);
    spotdog_init(&state, &sample, &cmd);
    write_command(&state, &cmd);
    while (read_line(stdin, buf, sizeof buf)) {
        ++line;
        if (steer(&state, buf, line)) continue;
        parse_sample(buf, &sample, line);
        spotdog_step(&state, &sample, &cmd);
        write_command(&state, &cmd);
    }
    return 0;
}
