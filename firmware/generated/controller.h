/*
 * controller.h: controller exported by snake-export 0.1.0.
 * genome sha256 ec8fc45d7f20e22e2c9148bafa8e4b550e1d2040545f9a89fb46c3c729b50c32 (key 826, 44 nodes, 4799 connections)
 * NEAT config sha256 a4dbc5610274931c7b8bee0c827ecc8401efe361bfdd87336be89a79537d5958
 * task config sha256 4047634e181bbcd987d26c4a9b8f454a2c0cce6e826aeff06ef33999fec17cbb
 * tool snake-export 0.1.0
 * command snake-export ../models/paper/best.pkl --fold-affine -o generated/controller.c
 *
 * C99, freestanding: no heap, no stdio, no libm, no mutable globals. The caller owns all
 * state. snake_net_eval is the raw network (120 inputs, 2 outputs).
 * snake_ctrl_step is the whole controller of the deployment contract: the 120 used
 * LiDAR ranges in millimetres (every 3rd ray of 360, ray 0 forward, anticlockwise,
 * 0xFFFF = no return) and the body heading (int16, 1e-4 rad) in; 8 servo commands
 * out (int16, 1e-4 rad, clipped to +-7853).
 */
#ifndef SNAKE_CONTROLLER_H
#define SNAKE_CONTROLLER_H

#include <stdint.h>

#define SNAKE_NET_INPUTS 120
#define SNAKE_NET_OUTPUTS 2

/* Evaluate the network: in[SNAKE_NET_INPUTS] -> out[SNAKE_NET_OUTPUTS]. */
void snake_net_eval(const float in[], float out[]);

#define SNAKE_RANGES 120
#define SNAKE_JOINTS 8

/* Controller state: owned by the caller, set up by snake_ctrl_init. */
typedef struct {
    float theta;  /* gait phase accumulator, rad, in [0, 2 pi) */
    float omega;  /* last gait frequency, rad/s (telemetry) */
    float phi0;   /* last offset after the head-angle rule, rad (telemetry) */
} snake_ctrl_t;

void snake_ctrl_init(snake_ctrl_t *ctrl);

/* The network's inputs from the ranges: proximity 1 - min(mm, max) / max, in float32. */
void snake_ctrl_inputs(const uint16_t ranges_mm[SNAKE_RANGES], float in[SNAKE_NET_INPUTS]);

/* One control step of 83.3 ms: ranges in, servo counts out. */
void snake_ctrl_step(snake_ctrl_t *ctrl, const uint16_t ranges_mm[SNAKE_RANGES], int16_t heading,
                     int16_t servo[SNAKE_JOINTS]);

#endif /* SNAKE_CONTROLLER_H */
