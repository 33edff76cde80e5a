/* The one assertion of the firmware's C tests: counts a failed check and goes on. */
#ifndef SNAKE_TEST_CHECK_H
#define SNAKE_TEST_CHECK_H

#include <stdio.h>

static int failures;

#define CHECK(cond)                                                             \
    do {                                                                        \
        if (!(cond)) {                                                          \
            printf("  FAIL %s:%d: %s\n", __FILE__, __LINE__, #cond);            \
            failures++;                                                         \
        }                                                                       \
    } while (0)

#endif /* SNAKE_TEST_CHECK_H */
