"""Frame lengths on a classic CAN bus, with worst-case bit stuffing (Davis, Burns et al. 2007)."""


def frame_bits_worst_case(dlc: int) -> int:
    """Bits on the wire of a standard (11-bit) data frame of ``dlc`` bytes, interframe space included:
    47 fixed bits + 8 dlc, plus one stuff bit per four of the 34 + 8 dlc stuffable bits."""
    return 8 * dlc + 47 + (34 + 8 * dlc - 1) // 4

