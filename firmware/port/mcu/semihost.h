/* Semihosting on the target: text to the host's stdout, and the exit code QEMU passes on. */
#ifndef SNAKE_SEMIHOST_H
#define SNAKE_SEMIHOST_H

void snake_semihost_write(const char *text);
void snake_semihost_exit(int code) __attribute__((noreturn));

#endif /* SNAKE_SEMIHOST_H */
