/*
 * controller.h: controller exported by snake-export 0.1.0.
 * genome sha256 82075f594cd555c05282016897a2eea430632cef2ca2fb1dacaef2d2b67fe558 (key 64, 3 nodes, 36 connections)
 * NEAT config sha256 33eaa873582e29f8c91f135cd4c46736b16b007cb51f5ae85c9194040b3a0e3c
 * task config sha256 b65e5c7c99604a9148135de22b5aa3d2481fee8b1cb781e580d58dff0728cd25
 * tool snake-export 0.1.0
 * command snake-export ../models/nav/best.pkl --fold-when-affine -o generated/controller.c
 *
 * C99, freestanding: no heap, no stdio, no libm. The caller owns the controller's state;
 * the network keeps its node values in one static array (snake_v, whose addresses the
 * connection table holds), so snake_net_eval and snake_ctrl_step are not reentrant:
 * call them from one context at a time. snake_net_eval is the raw network (27 inputs, 2 outputs).
 * snake_ctrl_step is the whole controller of the deployment contract: the 120 used
 * LiDAR ranges in millimetres (every 3rd ray of 360, ray 0 forward, anticlockwise,
 * 0xFFFF = no return) and the body heading (int16, 1e-4 rad) in; 8 servo commands
 * out (int16, 1e-4 rad, clipped to +-7853).
 */
#ifndef SNAKE_CONTROLLER_H
#define SNAKE_CONTROLLER_H

#include <stdint.h>

#define SNAKE_NET_INPUTS 27
#define SNAKE_NET_OUTPUTS 2

/* The network's input type: float32. */
typedef float snake_net_in_t;

/* Evaluate the network: in[SNAKE_NET_INPUTS] -> out[SNAKE_NET_OUTPUTS]. */
void snake_net_eval(const snake_net_in_t in[], float out[]);

#define SNAKE_RANGES 120
#define SNAKE_JOINTS 8
#define SNAKE_NEEDS_GOAL 1  /* input set nav: GOAL_VECTOR is an input */

/* GOAL_VECTOR: the goal's bearing and the head's yaw, both relative to the body heading
 * (int16, 1e-4 rad, anticlockwise), and the goal's distance (uint16 mm, 0xFFFF = beyond). */
typedef struct {
    int16_t bearing;
    uint16_t distance_mm;
    int16_t head_yaw;
} snake_goal_t;

/* Controller state: owned by the caller, set up by snake_ctrl_init. */
typedef struct {
    float theta;  /* gait phase accumulator, rad, in [0, 2 pi) */
    float omega;  /* last gait frequency, rad/s (telemetry) */
    float phi0;   /* last offset after the head-angle rule, rad (telemetry) */
} snake_ctrl_t;

void snake_ctrl_init(snake_ctrl_t *ctrl);

/* The network's inputs: 24 body-frame sectors of the ranges (minimum of each as
 * 1 - min(mm, max) / max), sin and cos of the goal bearing, min(distance, range) / range. */
void snake_ctrl_inputs(const uint16_t ranges_mm[SNAKE_RANGES], const snake_goal_t *goal, snake_net_in_t in[SNAKE_NET_INPUTS]);

/* One control step of 83.3 ms: ranges, heading and goal in, servo counts out. */
void snake_ctrl_step(snake_ctrl_t *ctrl, const uint16_t ranges_mm[SNAKE_RANGES], int16_t heading,
                     const snake_goal_t *goal, int16_t servo[SNAKE_JOINTS]);

#endif /* SNAKE_CONTROLLER_H */
