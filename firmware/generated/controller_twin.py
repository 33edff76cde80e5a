"""controller_twin.py: the float32 twin of controller.c, exported by snake-export 0.1.0.

genome sha256 a7b60e347a76c15dda3ed2eaf097a10eae507580ccf1e0482e324822315c08b1 (key 1703, 27 nodes, 1216 connections)
NEAT config sha256 ed64338dbfdb651c66634379decd6ada19d227fb1cad1e900fe977606c2ed135
task config sha256 4b7b491948d28a8544ab3c7971e883f54adc14af74847a9648942862988f094a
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
    [_f(w) for w in (-61.6728096, -102.053406, -58.5115242, 157.22374, -3.92194748, -128.533981, 34.551712, -42.2843475, -18.5066357, 54.1829643, 16.1305885, -3.12212348, -182.443573, 42.4614296, 8.00862122, 42.0793762, 130.324554, 119.375153, -403.912964, -215.76767, 215.349701, -258.966095, -419.883667, 56.6113091, -111.65081, 570.876343, -28.8415337, 103.616867, 215.092285, -22.9947987, -156.038483, -0.55479455, 33.4722672, -32.9957771, -33.9916267, -477.193085, -98.449585, -1.73377848, 121.656227, -55.9234848, -47.1997299, 113.820389, 71.7580566, 285.445892, 389.106049, 30.5753517, 100.090958, 254.432785, 62.2052498, -169.489487, -19.7308769, 86.5109634, 40.6834526, -0.770344257, -144.132416, 32.7671356, -66.7772598, 147.574539, -51.5453491, 255.727692, -280.029327, 4.55932951, -46.9563103, -24.017004, -191.504532, -248.856995, -40.3541832, 190.930527, 254.710983, -56.3870544, -135.885406, 290.17807, 45.4473572, 200.641724, 72.609314, -199.318878, -50.590477, -47.8627548, -254.332077, -15.2817097, 4.5375948, 86.323555, 306.909546, 105.932831, -21.3084316, -90.4869385, 39.7405586, -77.179924, -20.7030106, -20.4369717, -163.435089, -8.38425732, -3.00029659, 329.030792, 103.198433, -95.5957413, 53.6525917, -8.21943474, 20.4079151, 60.7365417, -88.0439072, 61.1922798, -10.4429188, 21.779232, -257.731903, 172.010208, 166.337708, -104.428253, 21.4006081, -136.623795, 11.7316046, 18.6808224, 142.678207, -112.923843, -22.9217167, 142.922134, 50.298111, -42.7960243, 223.383575, -309.010071)],
    [_f(w) for w in (-69.7248154, 26.7749996, 126.860298, -237.803894, 11.2270927, 742.804871, 213.422729, 450.199951, 823.223389, 609.479614, -1082.30725, 857.604736, 708.58429, 198.114212, -620.7771, -125.434509, 19.7151413, 1128.6875, 86.8267822, 497.933411, 210.185883, 51.0028572, 647.244507, 380.495544, -66.1966019, -19.3237095, 28.8368931, 405.825989, -529.236633, -477.798553, 1707.71326, 349.236633, -120.007736, 102.829575, -59.363781, 80.1362381, 180.471954, 42.9953651, -356.638, -116.43251, 122.50209, -161.953064, 330.955597, -373.485107, -386.148895, -22.4440899, -187.498291, -122.156754, -418.865936, -576.713501, -80.280098, -720.489807, 657.369934, -685.582214, 481.479919, -18.043787, 214.605057, -1032.95789, 5.2810359, -450.167358, 503.71814, 47.1458664, 96.0066071, 27.7386932, 378.709747, 204.734879, -22.5840855, -153.888855, 86.3655396, 96.702713, 83.6780396, 40.6665535, 16.9491329, -12.358427, -171.711624, 11.9944592, 143.079254, -103.826591, 269.468842, -67.6408844, 124.354309, -103.092667, -97.5003204, -933.15802, 8.27382851, -39.4960747, -155.733475, 160.807434, -195.206955, -316.158997, 799.891052, 294.30899, -461.774109, 12.0171871, -673.966553, 321.392059, -126.889587, -328.507446, -127.426811, -371.327637, -175.072433, 483.947723, -124.916527, -322.219849, -149.413712, -604.458679, -225.306183, 433.874725, -105.881538, -616.981079, -136.352097, -417.256012, -671.665771, -128.490601, -657.640991, -83.8000259, -50.7820282, 27.057312, -195.479874, -153.285706)],
]
FOLD_C = [_f(c) for c in (5.23541069, 198.441742,)]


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

# The training task this controller was exported for (its sha256 is in the provenance):
# the simulator side of snake-sil runs this task.
TASK_JSON = '{"collision": {"separation_s": 1.0}, "episode": {"goal_radius_eval_m": 0.5, "goal_radius_train_m": 0.5, "max_collisions": 6, "max_steps": 20000, "no_progress_min_m": 0.2, "no_progress_window_steps": 120}, "fitness": {"beta_c": 3.0, "beta_p": 20.0, "epsilon_m": 0.005, "gamma": 20.0, "goal_bonus": 2000.0, "lambda_live": 0.05, "x_max_m": 3.5, "x_min_m": -0.5}, "gait": {"alpha_rad": 0.6, "delta_rad": 0.5235987755982988, "offset_joints": "all", "offset_scale": 0.3}, "head_angle": {"max_deg": 45.0, "override_phi0": 1.0}, "inputs": {"goal_range_m": 5.0, "sectors": 24, "set": "paper"}, "lidar": {"backend": "analytic", "max_range_m": 5.0, "mount_height_m": 0.1}, "mapping": {"a": 0.5, "b": 2.0, "phi0_slew": 0.0, "tau": 3.0}, "physics": {"control_period_s": 0.08333333333333333, "gravity_m_s2": 9.81, "physics_hz": 60, "routing_step_s": 0.01, "solver_iterations": 25}}'
INPUT_SET = "paper"
MAX_RANGE_MM = 5000
SERVO_LIMIT = 7853
JOINT_PHASE = [_f(p) for p in (0.0, 0.52359879, 1.04719758, 1.57079637, 2.09439516, 2.61799383, 3.14159274, 3.66519141,)]


def inputs_from_sensors(ranges_mm, goal=None):
    """snake_ctrl_inputs of the C: proximity 1 - min(mm, max) * scale, in float32 (goal unused)."""
    return [_f(1.0 - _f(float(min(int(mm), MAX_RANGE_MM)) * _F_INPUT_SCALE)) for mm in ranges_mm]


class Controller:
    """The controller layer of the C: ``step(ranges_mm, heading, goal) -> servo counts``.

    ``goal`` is GOAL_VECTOR's (bearing, distance mm, head yaw), unused by this input set.
    ``net`` replaces this file's network by another that computes the same bits (the
    trainer's vectorised evaluation of a folded network); ``step(..., inputs=)`` takes the
    network inputs precomputed the way this file computes them.
    """

    def __init__(self, net=None):
        self.net = net_eval if net is None else net
        self.theta = 0.0
        self.omega = 0.0
        self.phi0 = 0.0

    def step(self, ranges_mm, heading, goal=None, inputs=None):
        if len(ranges_mm) != 120:
            raise ValueError("step takes 120 ranges, not %d" % len(ranges_mm))
        if inputs is None:
            inputs = inputs_from_sensors(ranges_mm)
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
