"""controller_twin.py: the float32 twin of controller.c, exported by snake-export 0.1.0.

genome sha256 ec8fc45d7f20e22e2c9148bafa8e4b550e1d2040545f9a89fb46c3c729b50c32 (key 826, 44 nodes, 4799 connections)
NEAT config sha256 a4dbc5610274931c7b8bee0c827ecc8401efe361bfdd87336be89a79537d5958
task config sha256 4047634e181bbcd987d26c4a9b8f454a2c0cce6e826aeff06ef33999fec17cbb
tool snake-export 0.1.0
command snake-export ../models/paper/best.pkl --fold-affine -o generated/controller.c

Pure Python, standard library only. Every operation of the C is here in the same order,
its result rounded to float32 (``_f``), so the two compute the same bits. Do not edit.
"""

import struct

_PACK = struct.Struct("<f")
_U32 = struct.Struct("<I")
_F32_OVERFLOW = 3.4028235677973366e38  # FLT_MAX plus half an ulp: rounds to infinity


def _f(x):
    """Round a Python float to the nearest float32 (ties to even), as IEEE 754 does."""
    try:
        return _PACK.unpack(_PACK.pack(x))[0]
    except OverflowError:
        if abs(x) < _F32_OVERFLOW:
            return 3.4028234663852886e38 if x > 0 else -3.4028234663852886e38
        return float("inf") if x > 0 else float("-inf")


def _bits(x):
    return _U32.unpack(_PACK.pack(x))[0]


def _from_bits(u):
    return _PACK.unpack(_U32.pack(u & 0xFFFFFFFF))[0]


def _trunc(x):
    """(int32_t)x of the C: toward zero."""
    return int(x)


def _pow2(k):
    return _from_bits((k + 127) << 23)


def expf(x):
    if x != x:
        return x
    if x > 88.0:
        x = 88.0
    if x < -87.0:
        return 0.0
    t = _f(x * _F_LOG2E)
    k = _trunc(_f(t + (0.5 if t >= 0.0 else -0.5)))
    kf = float(k)
    r = _f(x - _f(kf * _F_LN2_HI))
    r = _f(r - _f(kf * _F_LN2_LO))
    p = _F_E7
    for c in (_F_E6, _F_E5, _F_E4, _F_E3, 0.5, 1.0, 1.0):
        p = _f(_f(p * r) + c)
    return _f(p * _pow2(k))


def tanhf(x):
    a = -x if x < 0.0 else x
    if a > 9.0:
        y = 1.0
    elif a < 0.25:
        z = _f(a * a)
        q = _F_T9
        for c in (_F_T7, _F_T5, _F_T3):
            q = _f(_f(q * z) + c)
        y = _f(a + _f(_f(a * z) * q))
    else:
        e = expf(_f(a + a))
        y = _f(1.0 - _f(2.0 / _f(e + 1.0)))
    return -y if x < 0.0 else y


def sinf(x):
    if x != x or x > 300.0 or x < -300.0:
        return _f(x - x)
    t = _f(x * _F_TWO_OVER_PI)
    k = _trunc(_f(t + (0.5 if t >= 0.0 else -0.5)))
    kf = float(k)
    r = _f(x - _f(kf * _F_PIO2_1))
    r = _f(r - _f(kf * _F_PIO2_2))
    r = _f(r - _f(kf * _F_PIO2_3))
    z = _f(r * r)
    if k & 1 == 0:
        p = _F_S9
        for c in (_F_S7, _F_S5, _F_S3):
            p = _f(_f(p * z) + c)
        p = _f(r + _f(_f(r * z) * p))
    else:
        p = _F_C8
        for c in (_F_C6, _F_C4, -0.5):
            p = _f(_f(p * z) + c)
        p = _f(1.0 + _f(z * p))
    return p if k & 2 == 0 else -p


_F_LOG2E = _f(1.44269502)
_F_LN2_HI = _f(0.693145752)
_F_LN2_LO = _f(1.42860677e-06)
_F_E7 = _f(0.000198412701)
_F_E6 = _f(0.00138888892)
_F_E5 = _f(0.00833333377)
_F_E4 = _f(0.0416666679)
_F_E3 = _f(0.166666672)
_F_T9 = _f(0.0218694881)
_F_T7 = _f(-0.0539682545)
_F_T5 = _f(0.13333334)
_F_T3 = _f(-0.333333343)
_F_TWO_OVER_PI = _f(0.636619747)
_F_PIO2_1 = _f(1.57080078)
_F_PIO2_2 = _f(-4.45358455e-06)
_F_PIO2_3 = _f(-8.70551631e-10)
_F_S9 = _f(2.75573188e-06)
_F_S7 = _f(-0.000198412701)
_F_S5 = _f(0.00833333377)
_F_S3 = _f(-0.166666672)
_F_C8 = _f(2.48015876e-05)
_F_C6 = _f(-0.00138888892)
_F_C4 = _f(0.0416666679)
_F_FLT_MAX = _f(3.40282347e+38)
_F_SQRT2 = _f(1.41421354)
_F_L9 = _f(0.111111112)
_F_L7 = _f(0.142857149)
_F_L5 = _f(0.200000003)
_F_L3 = _f(0.333333343)
_F_3_4 = _f(3.4000001)
_F_0_005 = _f(0.00499999989)
_F_SELU_L = _f(1.05070102)
_F_SELU_LA = _f(1.75809932)
_F_0_2 = _f(0.200000003)
_F_1E_7 = _f(1.00000001e-07)
_F_INPUT_SCALE = _f(0.000199999995)
_F_MAP_A = _f(0.5)
_F_MAP_B = _f(2.0)
_F_MAP_TAU = _f(3.0)
_F_HEADING_LSB = _f(9.99999975e-05)
_F_HEAD_MAX = _f(0.785398185)
_F_HEAD_OVERRIDE = _f(1.0)
_F_ALPHA = _f(0.600000024)
_F_DT = _f(0.0833333358)
_F_TWO_PI = _f(6.28318548)
_F_OFFSET_SCALE = _f(0.300000012)
_F_SERVO_PER_RAD = _f(10000.0)


FOLD_A = [
    [_f(w) for w in (-617.545166, -147.717529, 86.8679657, 10.1993837, -187.602615, -1373.17175, 375.751343, -613.045776, -589.550964, 784.747925, -17.5836964, -143.550919, 445.395782, -31.0668736, 542.621765, 187.096252, 309.839417, -153.961945, -891.5354, 68.4038467, 97.4803162, -502.690216, 743.706726, -595.733704, 218.4711, 42.3942146, 201.436966, 308.971893, 319.768341, -94.8644028, -183.702057, 408.349945, -645.356445, -431.28833, 641.52478, -472.08075, 583.70813, 7.15841246, 3.53414726, -530.000244, -795.032654, 263.053131, 627.359436, 300.270691, 594.174744, 1204.89661, 42.1012306, 612.15387, -315.524658, 205.591797, 383.264557, 49.1096764, 116.340248, -145.361969, 230.536057, 473.216644, -365.553436, 840.741394, -190.350082, 77.9908142, 129.852142, -472.588531, 135.439972, 103.876099, 180.915421, -151.973053, 209.270935, 775.534851, 53.9640388, 755.037537, -146.560654, 349.749847, 217.824249, -252.978149, 341.820953, -111.663109, -180.363297, -56.2481155, -86.3489914, -624.792236, 1141.3905, 918.909363, 452.405304, 325.478943, 257.155212, 61.3033638, -436.561768, -690.852112, -130.906204, -226.070236, -224.785217, 123.493256, -931.466492, 267.934998, 354.639404, -680.400085, 263.553925, -21.1315079, 527.772705, 58.6198425, -354.022919, 260.160706, -85.5786438, 18.3434753, -75.9540634, 943.286865, 342.033325, 495.105438, 336.132477, -704.27417, -381.663635, 201.984726, 160.669235, -327.389526, 263.321655, 466.753754, 187.881454, 334.907776, 147.988556, -100.719933)],
    [_f(w) for w in (607.0354, -181.773788, 327.548004, -619.249939, -83.4295425, 1978.41125, -231.944122, 967.246521, 951.400818, 829.743042, -1228.52942, 860.280457, 638.21405, 128.32785, -319.898285, 44.47369, 79.3483353, 1158.37524, 1223.93823, -388.716858, 249.324158, 1134.26941, -297.825897, -94.0694962, 164.030411, -755.5177, -211.188843, -556.232666, -707.374573, -468.992767, 1932.1261, 74.0439606, 631.821228, -205.817123, 215.401245, 519.836731, -506.882996, 676.512939, -250.350464, 98.7974167, 1149.599, -341.69339, 609.410156, -377.895416, -482.525513, -852.654297, 105.145317, -794.547241, 41.3338127, -510.989746, -815.421082, -747.8927, 144.21402, -694.070251, 1217.61829, -300.108276, 1042.99854, -1490.84253, 737.577698, -323.665588, 228.883713, 1171.26819, 351.998871, -423.320587, 500.222168, 241.77417, 152.204041, -233.550323, 1116.32617, -692.632812, -146.978333, -165.939758, -90.781456, 742.258606, -209.897125, 1147.74585, 616.76416, -145.690201, -455.770264, 452.24054, -2045.50317, -501.096771, -782.85022, -900.873535, 481.138275, -635.570984, 233.303802, 242.033554, -1094.63403, -692.572083, 611.664551, 262.612823, 472.911163, -134.567444, -857.028625, 711.245544, -118.511772, -723.856995, -882.874756, -14.9751673, 368.7323, 196.082413, 811.245117, -414.648529, -807.916748, -522.658142, -447.86084, 392.825348, -330.72345, 49.0313988, -168.758835, -493.318817, -545.96582, 552.178162, -986.006958, -232.88652, -107.887344, -443.4133, 287.65271, -273.021057)],
]
FOLD_C = [_f(c) for c in (49.6643028, 193.317245,)]


def net_eval(inputs):
    """y = A x + c (the folded network): 120 floats in, 2 float32 out."""
    if len(inputs) != 120:
        raise ValueError("net_eval takes 120 inputs, not %d" % len(inputs))
    x = [_f(float(v)) for v in inputs]
    out = []
    for row, c in zip(FOLD_A, FOLD_C):
        s = c
        for a, xi in zip(row, x):
            s = _f(s + _f(a * xi))
        out.append(s)
    return out

MAX_RANGE_MM = 5000
SERVO_LIMIT = 7853
JOINT_PHASE = [_f(p) for p in (0.0, 0.52359879, 1.04719758, 1.57079637, 2.09439516, 2.61799383, 3.14159274, 3.66519141,)]


def inputs_from_ranges(ranges_mm):
    """snake_ctrl_inputs of the C: proximity 1 - min(mm, max) * scale, in float32."""
    return [_f(1.0 - _f(float(min(int(mm), MAX_RANGE_MM)) * _F_INPUT_SCALE)) for mm in ranges_mm]


class Controller:
    """The controller layer of the C: ``step(ranges_mm, heading) -> servo counts``.

    ``net`` replaces this file's network by another that computes the same bits (the
    trainer's vectorised evaluation of a folded network); ``step(..., inputs=)`` takes the
    network inputs precomputed the way ``inputs_from_ranges`` computes them.
    """

    def __init__(self, net=None):
        self.net = net_eval if net is None else net
        self.theta = 0.0
        self.omega = 0.0
        self.phi0 = 0.0

    def step(self, ranges_mm, heading, inputs=None):
        if len(ranges_mm) != 120:
            raise ValueError("step takes 120 ranges, not %d" % len(ranges_mm))
        if inputs is None:
            inputs = inputs_from_ranges(ranges_mm)
        o = [0.0 if v != v else v for v in self.net(inputs)]
        omega = _f(_F_MAP_A + _f(_F_MAP_B * _f(1.0 / _f(1.0 + expf(-_f(o[0] / _F_MAP_TAU))))))
        phi0 = tanhf(_f(o[1] / _F_MAP_TAU))
        h = _f(float(int(heading)) * _F_HEADING_LSB)
        if h > _F_HEAD_MAX:
            phi0 = _F_HEAD_OVERRIDE
        elif h < -_F_HEAD_MAX:
            phi0 = -_F_HEAD_OVERRIDE
        self.omega = omega
        self.phi0 = phi0
        self.theta = _f(self.theta + _f(omega * _F_DT))
        if self.theta >= _F_TWO_PI:
            self.theta = _f(self.theta - _F_TWO_PI)
        offset = _f(phi0 * _F_OFFSET_SCALE)
        servo = []
        for i in range(8):
            target = _f(_F_ALPHA * sinf(_f(self.theta - JOINT_PHASE[i])))
            if True:
                target = _f(target + offset)
            q = _f(target * _F_SERVO_PER_RAD)
            counts = _trunc(_f(q + (0.5 if q >= 0.0 else -0.5)))
            servo.append(max(-SERVO_LIMIT, min(SERVO_LIMIT, counts)))
        return servo
