/*
 * controller.c: exported by snake-export 0.1.0; do not edit, re-export.
 * genome sha256 a7b60e347a76c15dda3ed2eaf097a10eae507580ccf1e0482e324822315c08b1 (key 1703, 27 nodes, 1216 connections)
 * NEAT config sha256 ed64338dbfdb651c66634379decd6ada19d227fb1cad1e900fe977606c2ed135
 * task config sha256 4b7b491948d28a8544ab3c7971e883f54adc14af74847a9648942862988f094a
 * tool snake-export 0.1.0
 * command snake-export ../models/paper/best.pkl --fold-affine -o generated/controller.c
 *
 * Network: 120 inputs, 2 outputs, 27 nodes, 1216 connections, folded to y = A x + c.
 * Evaluation is the folded affine form: the genome is affine (identity nodes, sum
 * aggregation), so its nodes compose into one 2 x 120 matrix and an offset, evaluated
 * row by row as a running float32 sum from the offset, in input order.
 * Build with -ffp-contract=off: contracting a * b + c into an FMA changes the float32
 * result, and controller_twin.py computes exactly what this does.
 */
#include "controller.h"

typedef union {
    float f;
    uint32_t u;
} snake_f32_bits;

/* 2^k for -126 <= k <= 127, built from the exponent bits. */
static float snake_pow2(int32_t k)
{
    snake_f32_bits b;
    b.u = (uint32_t)(k + 127) << 23;
    return b.f;
}

/* exp(x), NaN passed through: x = k ln2 + r, |r| <= ln2/2, degree-7 Taylor polynomial; 0 below -87, exp(88) above 88. */
static float snake_expf(float x)
{
    float t, kf, r, p;
    int32_t k;
    if (x != x) {
        return x;
    }
    if (x > 88.0f) {
        x = 88.0f;
    }
    if (x < -87.0f) {
        return 0.0f;
    }
    t = x * 1.44269502f;
    k = (int32_t)(t + (t >= 0.0f ? 0.5f : -0.5f));
    kf = (float)k;
    r = x - kf * 0.693145752f;
    r = r - kf * 1.42860677e-06f;
    p = 0.000198412701f;
    p = p * r + 0.00138888892f;
    p = p * r + 0.00833333377f;
    p = p * r + 0.0416666679f;
    p = p * r + 0.166666672f;
    p = p * r + 0.5f;
    p = p * r + 1.0f;
    p = p * r + 1.0f;
    return p * snake_pow2(k);
}

/* tanh(x): odd polynomial below 0.25, 1 - 2 / (exp(2|x|) + 1) up to 9, 1 beyond. */
static float snake_tanhf(float x)
{
    float a = x < 0.0f ? -x : x;
    float y, z, q, e;
    if (a > 9.0f) {
        y = 1.0f;
    } else if (a < 0.25f) {
        z = a * a;
        q = 0.0218694881f;
        q = q * z + -0.0539682545f;
        q = q * z + 0.13333334f;
        q = q * z + -0.333333343f;
        y = a + (a * z) * q;
    } else {
        e = snake_expf(a + a);
        y = 1.0f - 2.0f / (e + 1.0f);
    }
    return x < 0.0f ? -y : y;
}

/* sin(x) for |x| <= 300: x = k pi/2 + r in three exact parts, polynomials on |r| <= pi/4. */
static float snake_sinf(float x)
{
    float t, kf, r, z, p;
    int32_t k;
    if (x != x || x > 300.0f || x < -300.0f) {
        return x - x; /* NaN for NaN and infinities; outside the domain */
    }
    t = x * 0.636619747f;
    k = (int32_t)(t + (t >= 0.0f ? 0.5f : -0.5f));
    kf = (float)k;
    r = x - kf * 1.57080078f;
    r = r - kf * -4.45358455e-06f;
    r = r - kf * -8.70551631e-10f;
    z = r * r;
    if ((k & 1) == 0) {
        p = 2.75573188e-06f;
        p = p * z + -0.000198412701f;
        p = p * z + 0.00833333377f;
        p = p * z + -0.166666672f;
        p = r + (r * z) * p;
    } else {
        p = 2.48015876e-05f;
        p = p * z + -0.00138888892f;
        p = p * z + 0.0416666679f;
        p = p * z + -0.5f;
        p = 1.0f + z * p;
    }
    return (k & 2) == 0 ? p : -p;
}


/* y = A x + c, the network composed in float64 and rounded once to float32. */
static const float snake_a[SNAKE_NET_OUTPUTS][SNAKE_NET_INPUTS] = {
    {
        -61.6728096f, -102.053406f, -58.5115242f, 157.22374f, -3.92194748f, -128.533981f,
        34.551712f, -42.2843475f, -18.5066357f, 54.1829643f, 16.1305885f, -3.12212348f,
        -182.443573f, 42.4614296f, 8.00862122f, 42.0793762f, 130.324554f, 119.375153f,
        -403.912964f, -215.76767f, 215.349701f, -258.966095f, -419.883667f, 56.6113091f,
        -111.65081f, 570.876343f, -28.8415337f, 103.616867f, 215.092285f, -22.9947987f,
        -156.038483f, -0.55479455f, 33.4722672f, -32.9957771f, -33.9916267f, -477.193085f,
        -98.449585f, -1.73377848f, 121.656227f, -55.9234848f, -47.1997299f, 113.820389f,
        71.7580566f, 285.445892f, 389.106049f, 30.5753517f, 100.090958f, 254.432785f,
        62.2052498f, -169.489487f, -19.7308769f, 86.5109634f, 40.6834526f, -0.770344257f,
        -144.132416f, 32.7671356f, -66.7772598f, 147.574539f, -51.5453491f, 255.727692f,
        -280.029327f, 4.55932951f, -46.9563103f, -24.017004f, -191.504532f, -248.856995f,
        -40.3541832f, 190.930527f, 254.710983f, -56.3870544f, -135.885406f, 290.17807f,
        45.4473572f, 200.641724f, 72.609314f, -199.318878f, -50.590477f, -47.8627548f,
        -254.332077f, -15.2817097f, 4.5375948f, 86.323555f, 306.909546f, 105.932831f,
        -21.3084316f, -90.4869385f, 39.7405586f, -77.179924f, -20.7030106f, -20.4369717f,
        -163.435089f, -8.38425732f, -3.00029659f, 329.030792f, 103.198433f, -95.5957413f,
        53.6525917f, -8.21943474f, 20.4079151f, 60.7365417f, -88.0439072f, 61.1922798f,
        -10.4429188f, 21.779232f, -257.731903f, 172.010208f, 166.337708f, -104.428253f,
        21.4006081f, -136.623795f, 11.7316046f, 18.6808224f, 142.678207f, -112.923843f,
        -22.9217167f, 142.922134f, 50.298111f, -42.7960243f, 223.383575f, -309.010071f,
    },
    {
        -69.7248154f, 26.7749996f, 126.860298f, -237.803894f, 11.2270927f, 742.804871f,
        213.422729f, 450.199951f, 823.223389f, 609.479614f, -1082.30725f, 857.604736f,
        708.58429f, 198.114212f, -620.7771f, -125.434509f, 19.7151413f, 1128.6875f,
        86.8267822f, 497.933411f, 210.185883f, 51.0028572f, 647.244507f, 380.495544f,
        -66.1966019f, -19.3237095f, 28.8368931f, 405.825989f, -529.236633f, -477.798553f,
        1707.71326f, 349.236633f, -120.007736f, 102.829575f, -59.363781f, 80.1362381f,
        180.471954f, 42.9953651f, -356.638f, -116.43251f, 122.50209f, -161.953064f,
        330.955597f, -373.485107f, -386.148895f, -22.4440899f, -187.498291f, -122.156754f,
        -418.865936f, -576.713501f, -80.280098f, -720.489807f, 657.369934f, -685.582214f,
        481.479919f, -18.043787f, 214.605057f, -1032.95789f, 5.2810359f, -450.167358f,
        503.71814f, 47.1458664f, 96.0066071f, 27.7386932f, 378.709747f, 204.734879f,
        -22.5840855f, -153.888855f, 86.3655396f, 96.702713f, 83.6780396f, 40.6665535f,
        16.9491329f, -12.358427f, -171.711624f, 11.9944592f, 143.079254f, -103.826591f,
        269.468842f, -67.6408844f, 124.354309f, -103.092667f, -97.5003204f, -933.15802f,
        8.27382851f, -39.4960747f, -155.733475f, 160.807434f, -195.206955f, -316.158997f,
        799.891052f, 294.30899f, -461.774109f, 12.0171871f, -673.966553f, 321.392059f,
        -126.889587f, -328.507446f, -127.426811f, -371.327637f, -175.072433f, 483.947723f,
        -124.916527f, -322.219849f, -149.413712f, -604.458679f, -225.306183f, 433.874725f,
        -105.881538f, -616.981079f, -136.352097f, -417.256012f, -671.665771f, -128.490601f,
        -657.640991f, -83.8000259f, -50.7820282f, 27.057312f, -195.479874f, -153.285706f,
    },
};

static const float snake_c[SNAKE_NET_OUTPUTS] = { 5.23541069f, 198.441742f };

void snake_net_eval(const float in[], float out[])
{
    uint16_t i, j;
    for (j = 0u; j < SNAKE_NET_OUTPUTS; j++) {
        float s = snake_c[j];
        for (i = 0u; i < SNAKE_NET_INPUTS; i++) {
            s = s + snake_a[j][i] * in[i];
        }
        out[j] = s;
    }
}

/* Gait and deployment contract, from the training config (alpha 0.6, delta 0.523599, phi0 on all; input set paper). */
#define SNAKE_MAX_RANGE_MM 5000u
#define SNAKE_INPUT_SCALE 0.000199999995f    /* 1 / max range, per mm */
#define SNAKE_MAP_A 0.5f
#define SNAKE_MAP_B 2.0f
#define SNAKE_MAP_TAU 3.0f
#define SNAKE_HEADING_LSB 9.99999975e-05f
#define SNAKE_HEAD_MAX 0.785398185f    /* rad: 45.0 degrees */
#define SNAKE_HEAD_OVERRIDE 1.0f
#define SNAKE_ALPHA 0.600000024f
#define SNAKE_DT 0.0833333358f
#define SNAKE_TWO_PI 6.28318548f
#define SNAKE_OFFSET_SCALE 0.300000012f
#define SNAKE_SERVO_PER_RAD 10000.0f
#define SNAKE_SERVO_LIMIT 7853

/* i * delta for joint i (0 = head); the wave runs head to tail. */
static const float snake_joint_phase[SNAKE_JOINTS] = { 0.0f, 0.52359879f, 1.04719758f, 1.57079637f, 2.09439516f, 2.61799383f, 3.14159274f, 3.66519141f };

void snake_ctrl_init(snake_ctrl_t *ctrl)
{
    ctrl->theta = 0.0f;
    ctrl->omega = 0.0f;
    ctrl->phi0 = 0.0f;
}

void snake_ctrl_inputs(const uint16_t ranges_mm[SNAKE_RANGES], const snake_goal_t *goal, float in[SNAKE_NET_INPUTS])
{
    uint16_t i;
    (void)goal; /* input set paper: the rays only */
    for (i = 0u; i < SNAKE_RANGES; i++) {
        uint16_t mm = ranges_mm[i] < SNAKE_MAX_RANGE_MM ? ranges_mm[i] : (uint16_t)SNAKE_MAX_RANGE_MM;
        in[i] = 1.0f - (float)mm * SNAKE_INPUT_SCALE;
    }
}

void snake_ctrl_step(snake_ctrl_t *ctrl, const uint16_t ranges_mm[SNAKE_RANGES], int16_t heading,
                     const snake_goal_t *goal, int16_t servo[SNAKE_JOINTS])
{
    float in[SNAKE_NET_INPUTS];
    float out[SNAKE_NET_OUTPUTS];
    float omega, phi0, offset, target, q;
    float h;
    int32_t counts;
    uint16_t i;
    snake_ctrl_inputs(ranges_mm, goal, in);
    snake_net_eval(in, out);
    for (i = 0u; i < SNAKE_NET_OUTPUTS; i++) {
        if (out[i] != out[i]) {
            out[i] = 0.0f; /* a NaN output steers straight at the base speed, never into the servos */
        }
    }
    omega = SNAKE_MAP_A + SNAKE_MAP_B * (1.0f / (1.0f + snake_expf(-(out[0] / SNAKE_MAP_TAU))));
    phi0 = snake_tanhf(out[1] / SNAKE_MAP_TAU);
    h = (float)heading * SNAKE_HEADING_LSB;
    if (h > SNAKE_HEAD_MAX) {
        phi0 = SNAKE_HEAD_OVERRIDE;
    } else if (h < -SNAKE_HEAD_MAX) {
        phi0 = -SNAKE_HEAD_OVERRIDE;
    }
    ctrl->omega = omega;
    ctrl->phi0 = phi0;
    ctrl->theta = ctrl->theta + omega * SNAKE_DT;
    if (ctrl->theta >= SNAKE_TWO_PI) {
        ctrl->theta = ctrl->theta - SNAKE_TWO_PI;
    }
    offset = phi0 * SNAKE_OFFSET_SCALE;
    for (i = 0u; i < SNAKE_JOINTS; i++) {
        target = SNAKE_ALPHA * snake_sinf(ctrl->theta - snake_joint_phase[i]);
        target = target + offset;
        q = target * SNAKE_SERVO_PER_RAD;
        counts = (int32_t)(q + (q >= 0.0f ? 0.5f : -0.5f));
        if (counts > SNAKE_SERVO_LIMIT) {
            counts = SNAKE_SERVO_LIMIT;
        } else if (counts < -SNAKE_SERVO_LIMIT) {
            counts = -SNAKE_SERVO_LIMIT;
        }
        servo[i] = (int16_t)counts;
    }
}
