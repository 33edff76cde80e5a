"""The bus and the software-in-the-loop harness: the simulated snake <== CAN ==> the firmware."""
