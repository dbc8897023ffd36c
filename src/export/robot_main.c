/*
 * Example firmware main for a microcontroller robot: an MPU-6050-class IMU and a PCA9685
 * servo board on one I2C bus, the controller ticking every SPOTDOG_DT_S seconds.
 *
 * You supply four functions for your board (Arduino/Teensy: Wire and micros(); ESP-IDF:
 * i2c_master_* and esp_timer_get_time(); STM32 HAL: HAL_I2C_* and a timer):
 *   int board_i2c_write(uint8_t addr, const uint8_t *bytes, unsigned n);     0 = ok
 *   int board_i2c_read(uint8_t addr, uint8_t reg, uint8_t *bytes, unsigned n); 0 = ok
 *   uint32_t board_micros(void);                        a free-running microsecond clock
 *   int board_foot_switch(int leg);       1 = foot down (FL, FR, RL, RR); see CONTACTS
 * and call robot_main() from your reset code, or rename it main.
 *
 * Build it with the controller, e.g. for a Teensy 4 class Cortex-M7:
 *   arm-none-eabi-gcc -std=c99 -O2 -ffp-contract=off -mthumb -mcpu=cortex-m7 -mfpu=fpv5-d16
 *     -mfloat-abi=hard -c robot_main.c spotdog.c
 * and for a Cortex-M4F add -DSPOTDOG_FLOAT with -mcpu=cortex-m4 -mfpu=fpv4-sp-d16.
 *
 * Before the first walk: mount the IMU with its axes on the trunk's (x forward, y left,
 * z up) or set IMU_AXES below; calibrate the servos (docs/real-robot.md, "Calibration")
 * and export again; hold the robot in the air for the first run. At power-up keep it
 * still for SPOTDOG_GYRO_CALIBRATION_S while the gyro calibrates.
 */
#include <stdint.h>

#include "spotdog.h"

int board_i2c_write(uint8_t addr, const uint8_t *bytes, unsigned n);
int board_i2c_read(uint8_t addr, uint8_t reg, uint8_t *bytes, unsigned n);
uint32_t board_micros(void);
int board_foot_switch(int leg);

/* The servo board: a PCA9685 at its default address, the servos on channels 0..7 in the
 * controller's order (FL θ1, FL θ2, FR θ1, FR θ2, RL θ1, RL θ2, RR θ1, RR θ2). */
#define PCA9685_ADDR 0x40
#define SERVO_CHANNEL0 0
/* The servos' pulse frame rate (Hz): 50 for analog servos, up to ~330 for digital ones.
 * The pulses are sent once per frame, the newest command at that moment. */
#ifndef SERVO_FRAME_HZ
#define SERVO_FRAME_HZ 50
#endif
/* The PCA9685's oscillator (Hz): nominally 25 MHz; measure yours for exact pulses. */
#define PCA9685_OSC_HZ 25000000.0

/* The IMU: an MPU-6050 at 0x68, gyro ±500 °/s (65.5 LSB per °/s), accelerometer ±4 g
 * (8192 LSB per g), digital low-pass at 98 Hz. */
#define MPU_ADDR 0x68
#define GYRO_RAD_S_PER_LSB (3.14159265358979323846 / 180.0 / 65.5)
#define ACCEL_MPS2_PER_LSB (9.80665 / 8192.0)
/* How the IMU's axes map onto the trunk's: trunk axis i is SIGN[i] * imu axis AXIS[i]. */
static const int IMU_AXIS[3] = {0, 1, 2};
static const int IMU_SIGN[3] = {1, 1, 1};

/* 1: foot switches on board_foot_switch(); 0: build spotdog.c with
 * -DSPOTDOG_CONTACTS_FROM_GAIT=1 and the switches are not read. */
#ifndef CONTACTS
#define CONTACTS 1
#endif

static int write_reg(uint8_t addr, uint8_t reg, uint8_t value) {
    uint8_t b[2];
    b[0] = reg;
    b[1] = value;
    return board_i2c_write(addr, b, 2);
}

static void wait_us(uint32_t us) {
    uint32_t start = board_micros();
    while ((uint32_t)(board_micros() - start) < us) {
    }
}

/* The controller's tick (µs). */
#define TICK_US ((uint32_t)(SPOTDOG_DT_S * 1e6 + 0.5))

/* Waits for the tick due at *next, then moves *next on by one tick. */
static void wait_tick(uint32_t *next) {
    while ((int32_t)(board_micros() - *next) < 0) {
    }
    *next += TICK_US;
}

static int pca9685_init(void) {
    /* prescale = round(osc / (4096 · rate)) − 1, written while asleep. */
    double prescale = PCA9685_OSC_HZ / (4096.0 * SERVO_FRAME_HZ) - 1.0;
    int err = write_reg(PCA9685_ADDR, 0x00, 0x10);              /* MODE1: sleep */
    err |= write_reg(PCA9685_ADDR, 0xFE, (uint8_t)(prescale + 0.5)); /* PRE_SCALE */
    err |= write_reg(PCA9685_ADDR, 0x00, 0x20);                 /* MODE1: awake, auto-increment */
    wait_us(500);
    err |= write_reg(PCA9685_ADDR, 0x01, 0x04);                 /* MODE2: totem pole */
    return err;
}

/* All eight pulses in one auto-incremented write (33 bytes). */
static int pca9685_pulses(const spotdog_real pulse_us[SPOTDOG_SERVOS]) {
    uint8_t b[1 + 4 * SPOTDOG_SERVOS];
    int i;
    b[0] = (uint8_t)(0x06 + 4 * SERVO_CHANNEL0); /* LEDn_ON_L */
    for (i = 0; i < SPOTDOG_SERVOS; i++) {
        double counts = (double)pulse_us[i] * 1e-6 * SERVO_FRAME_HZ * 4096.0;
        unsigned off = counts < 0.0 ? 0u : counts > 4095.0 ? 4095u : (unsigned)(counts + 0.5);
        b[1 + 4 * i] = 0;
        b[2 + 4 * i] = 0;
        b[3 + 4 * i] = (uint8_t)(off & 0xFF);
        b[4 + 4 * i] = (uint8_t)(off >> 8);
    }
    return board_i2c_write(PCA9685_ADDR, b, sizeof b);
}

static int mpu_init(void) {
    int err = write_reg(MPU_ADDR, 0x6B, 0x01); /* PWR_MGMT_1: awake, gyro X clock */
    wait_us(100000);
    err |= write_reg(MPU_ADDR, 0x1A, 0x02);    /* CONFIG: DLPF 98 Hz */
    err |= write_reg(MPU_ADDR, 0x19, 0x03);    /* SMPLRT_DIV: 1 kHz / 4 = 250 Hz */
    err |= write_reg(MPU_ADDR, 0x1B, 0x08);    /* GYRO_CONFIG: ±500 °/s */
    err |= write_reg(MPU_ADDR, 0x1C, 0x08);    /* ACCEL_CONFIG: ±4 g */
    return err;
}

/* The gyro's zero-rate offset (rad/s, IMU axes), measured at rest by calibrate_gyro(). */
static double gyro_offset[3];

/* The gyro in rad/s (IMU axes) and the accelerometer in m/s^2. */
static int read_imu(double raw_a[3], double raw_g[3]) {
    uint8_t b[14];
    int i;
    if (board_i2c_read(MPU_ADDR, 0x3B, b, sizeof b)) return 1; /* ACCEL_XOUT_H .. GYRO_ZOUT_L */
    for (i = 0; i < 3; i++) {
        raw_a[i] = (int16_t)((b[2 * i] << 8) | b[2 * i + 1]) * ACCEL_MPS2_PER_LSB;
        raw_g[i] = (int16_t)((b[8 + 2 * i] << 8) | b[9 + 2 * i]) * GYRO_RAD_S_PER_LSB;
    }
    return 0;
}

/* Averages the gyro for SPOTDOG_GYRO_CALIBRATION_S at the controller's tick while the
 * robot is at rest: an MPU-6050's zero-rate offset is up to ±20 °/s, which the attitude
 * filter's integral would take tens of seconds to learn and the yaw (which nothing else
 * corrects) would never lose. The simulator's steered walks do the same before they start. */
static int calibrate_gyro(void) {
    long n = (long)(SPOTDOG_GYRO_CALIBRATION_S / SPOTDOG_DT_S + 0.5), k;
    double raw_a[3], raw_g[3], sum[3] = {0.0, 0.0, 0.0};
    uint32_t next = board_micros();
    int i;
    for (k = 0; k < n; k++) {
        wait_tick(&next);
        if (read_imu(raw_a, raw_g)) return 1;
        for (i = 0; i < 3; i++) sum[i] += raw_g[i];
    }
    for (i = 0; i < 3; i++) gyro_offset[i] = n > 0 ? sum[i] / (double)n : 0.0;
    return 0;
}

/* The IMU into the sample, in the trunk frame; the servo angles are the last commanded
 * ones (hobby servos report none) and the foot switches as wired. */
static int read_sample(spotdog_sample *s, const spotdog_command *last) {
    double raw_a[3], raw_g[3];
    int i;
    if (read_imu(raw_a, raw_g)) return 1;
    for (i = 0; i < 3; i++) {
        s->accel_mps2[i] = (spotdog_real)(IMU_SIGN[i] * raw_a[IMU_AXIS[i]]);
        s->gyro_rad_s[i] = (spotdog_real)(IMU_SIGN[i] * (raw_g[IMU_AXIS[i]] - gyro_offset[IMU_AXIS[i]]));
    }
    for (i = 0; i < SPOTDOG_SERVOS; i++) s->servo_rad[i] = last->servo_rad[i];
    for (i = 0; i < SPOTDOG_LEGS; i++) s->contact[i] = CONTACTS ? board_foot_switch(i) != 0 : 0;
    return 0;
}

/* Stands the robot, then trots until the power goes; returns only on a bus error. */
int robot_main(void) {
    static spotdog_state state;
    static spotdog_command cmd;
    spotdog_sample sample;
    const uint32_t frame_us = 1000000u / SERVO_FRAME_HZ;
    uint32_t next, last_frame;
    int i;
    if (pca9685_init() || mpu_init()) return 1;
    /* Before the first command the servos are taken to be at the standing pose. */
    for (i = 0; i < SPOTDOG_SERVOS; i++) {
        cmd.servo_rad[i] = (spotdog_real)(i % 2 == 0 ? SPOTDOG_STAND_THETA1_RAD : SPOTDOG_STAND_THETA2_RAD);
    }
    wait_us(200000); /* the robot at rest */
    if (calibrate_gyro()) return 1; /* still at rest: set it down or hold it still */
    if (read_sample(&sample, &cmd)) return 1;
    spotdog_init(&state, &sample, &cmd);
    if (pca9685_pulses(cmd.pulse_us)) return 1;
    next = board_micros() + TICK_US;
    last_frame = board_micros();
    for (;;) {
        wait_tick(&next);
        if (read_sample(&sample, &cmd)) return 1;
        spotdog_step(&state, &sample, &cmd);
        /* The servo reads one pulse per frame: send the newest command once per frame. */
        if ((uint32_t)(board_micros() - last_frame) >= frame_us) {
            last_frame += frame_us;
            if (pca9685_pulses(cmd.pulse_us)) return 1;
        }
    }
}
