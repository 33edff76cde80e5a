/*
 * A peer on the target: the same network exported by another tool (peer_net.h, written by
 * snake-bench mcu --peers, defines SNAKE_PEER_EVAL(in, out), 0 on success) against this project's own
 * snake_net_eval, side by side in one image. For each parity vector it prints both outputs'
 * float bits ("peer K OURS0 OURS1 PEER0 PEER1"); then the marked regions snake-bench counts:
 * 1 the peer's evaluation, 2 ours, on the same inputs.
 */
#include <stdint.h>

#include "controller.h"
#include "peer_net.h"
#include "semihost.h"
#include "vectors.h"

int main(void)
{
    float in[SNAKE_NET_INPUTS];
    float ours[SNAKE_NET_OUTPUTS];
    float peer[SNAKE_NET_OUTPUTS];
    uint32_t step, j, errors = 0u;
    for (step = 0u; step < SNAKE_VECTOR_STEPS; step++) {
        snake_ctrl_inputs(snake_vector_in[step].ranges, &snake_vector_in[step].goal, in);
        snake_net_eval(in, ours);
        errors += (uint32_t)(SNAKE_PEER_EVAL(in, peer) != 0);
        snake_semihost_write("peer ");
        snake_semihost_write_uint(step);
        for (j = 0u; j < SNAKE_NET_OUTPUTS; j++) {
            snake_semihost_write(" ");
            snake_semihost_write_uint(snake_float_bits(ours[j]));
        }
        for (j = 0u; j < SNAKE_NET_OUTPUTS; j++) {
            snake_semihost_write(" ");
            snake_semihost_write_uint(snake_float_bits(peer[j]));
        }
        snake_semihost_write("\n");
    }
    snake_semihost_write("peer errors ");
    snake_semihost_write_uint(errors);
    snake_semihost_write("\n");
    snake_ctrl_inputs(snake_vector_in[2].ranges, &snake_vector_in[2].goal, in);
    snake_mark(0u); /* region 0: nothing, the markers' own cost */
    snake_mark(0u);
    snake_mark(1u);
    (void)SNAKE_PEER_EVAL(in, peer);
    snake_mark(1u);
    snake_mark(2u);
    snake_net_eval(in, ours);
    snake_mark(2u);
    return 0;
}
