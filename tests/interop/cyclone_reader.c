/* flexarm-cyclone-reader: a Cyclone DDS subscriber to a running flexarm-ilc experiment.
 *
 *   flexarm-cyclone-reader DOMAIN LAST_TRIAL TIMEOUT_S OUT_FILE
 *
 * Types come from idl/flexarm.idl through Cyclone's idlc, the same IDL that fastddsgen compiles
 * for the services. It reads
 *   flexarm/sensor          reliable, volatile (the plant's loop_writer is reliable)
 *   flexarm/plant_trial     reliable, transient local (trial_writer)
 *   flexarm/estimate_trial  reliable, transient local (trial_writer)
 * until it holds the PlantTrial and EstimateTrial of LAST_TRIAL for plant 0, or TIMEOUT_S
 * passes. It prints "cyclone reader: matched" once each reader is matched with a writer
 * (a test starts the experiment's supervisor only then, so that nothing is published before
 * the reader is there). It writes every sample to OUT_FILE, one line each, doubles with 17 significant
 * digits (so that the text identifies the double exactly):
 *   S trial idx stamp_ns theta_m arm_acc theta_a_encoder        live sensor sample
 *   T trial idx theta_m arm_acc theta_a_encoder u               PlantTrial, t = 0 .. N (u: "-" at N)
 *   E trial idx theta_a_hat                                     EstimateTrial
 * and checks, per trial, that the PlantTrial's vectors have N + 1 (u: N) elements, that every
 * live sample equals the PlantTrial's element for its index, and that the EstimateTrial has
 * N + 1 elements. It prints one line per trial and exits 0 when every trial 0 .. LAST_TRIAL
 * was received as a PlantTrial and an EstimateTrial and passed the checks, 1 otherwise,
 * 2 on bad arguments. Live samples of a trial that started before the reader matched may be
 * missing (volatile); they are reported, not failed.
 */
#include <errno.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "dds/dds.h"
#include "flexarm.h"

#define MAX_TRIALS 64
#define MAX_SAMPLES 65537

struct live_trial {
  uint32_t count;
  uint8_t *seen;     /* per index: received live */
  double *theta_m;   /* per index, live values */
  double *arm_acc;
  double *theta_a_encoder;
};

struct trial_check {
  int plant_trial;   /* received */
  int estimate_trial;
  uint32_t samples;  /* N + 1 from the PlantTrial */
  uint32_t mismatches;
  uint32_t live_compared;
  int sizes_ok;
};

static struct live_trial live[MAX_TRIALS];
static struct trial_check checks[MAX_TRIALS];

static double now_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int parse_long(const char *text, long lo, long hi, long *out) {
  char *end = NULL;
  errno = 0;
  long v = strtol(text, &end, 10);
  if (errno != 0 || end == text || *end != '\0' || v < lo || v > hi) return 0;
  *out = v;
  return 1;
}

static struct live_trial *live_for(int32_t trial) {
  if (trial < 0 || trial >= MAX_TRIALS) return NULL;
  struct live_trial *l = &live[trial];
  if (l->seen == NULL) {
    l->seen = calloc(MAX_SAMPLES, 1);
    l->theta_m = calloc(MAX_SAMPLES, sizeof(double));
    l->arm_acc = calloc(MAX_SAMPLES, sizeof(double));
    l->theta_a_encoder = calloc(MAX_SAMPLES, sizeof(double));
    if (!l->seen || !l->theta_m || !l->arm_acc || !l->theta_a_encoder) {
      fprintf(stderr, "out of memory\n");
      exit(1);
    }
  }
  return l;
}

static dds_entity_t make_reader(dds_entity_t participant, const dds_topic_descriptor_t *desc,
                                const char *name, int transient_local) {
  dds_entity_t topic = dds_create_topic(participant, desc, name, NULL, NULL);
  if (topic < 0) {
    fprintf(stderr, "dds_create_topic %s: %s\n", name, dds_strretcode(-topic));
    exit(1);
  }
  dds_qos_t *qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(qos, transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL
                                           : DDS_DURABILITY_VOLATILE);
  dds_qset_history(qos, DDS_HISTORY_KEEP_ALL, 0);
  dds_entity_t reader = dds_create_reader(participant, topic, qos, NULL);
  dds_delete_qos(qos);
  if (reader < 0) {
    fprintf(stderr, "dds_create_reader %s: %s\n", name, dds_strretcode(-reader));
    exit(1);
  }
  return reader;
}

static void on_sensor(const ilc_SensorSample *s, FILE *out) {
  if (s->plant_id != 0) return;
  fprintf(out, "S %" PRId32 " %" PRIu32 " %" PRIu64 " %.17g %.17g %.17g\n", s->trial, s->index,
          s->stamp_ns, s->theta_m, s->arm_acc, s->theta_a_encoder);
  struct live_trial *l = live_for(s->trial);
  if (l == NULL || s->index >= MAX_SAMPLES || l->seen[s->index]) return;
  l->seen[s->index] = 1;
  l->theta_m[s->index] = s->theta_m;
  l->arm_acc[s->index] = s->arm_acc;
  l->theta_a_encoder[s->index] = s->theta_a_encoder;
  ++l->count;
}

static void on_plant_trial(const ilc_PlantTrial *p, FILE *out) {
  if (p->plant_id != 0 || p->trial < 0 || p->trial >= MAX_TRIALS) return;
  struct trial_check *c = &checks[p->trial];
  const uint32_t n1 = p->theta_m._length;
  c->plant_trial = 1;
  c->samples = n1;
  c->sizes_ok = n1 > 1 && p->arm_acc._length == n1 && p->theta_a_encoder._length == n1 &&
                p->u._length + 1 == n1 && p->outcome == ilc_TRIAL_COMPLETED;
  for (uint32_t t = 0; t < n1 && t < p->arm_acc._length && t < p->theta_a_encoder._length; ++t) {
    if (t < p->u._length) {
      fprintf(out, "T %" PRId32 " %" PRIu32 " %.17g %.17g %.17g %.17g\n", p->trial, t,
              p->theta_m._buffer[t], p->arm_acc._buffer[t], p->theta_a_encoder._buffer[t],
              p->u._buffer[t]);
    } else {
      fprintf(out, "T %" PRId32 " %" PRIu32 " %.17g %.17g %.17g -\n", p->trial, t,
              p->theta_m._buffer[t], p->arm_acc._buffer[t], p->theta_a_encoder._buffer[t]);
    }
  }
  /* Live samples against the record (bit for bit: both are the plant's own doubles). */
  struct live_trial *l = live_for(p->trial);
  c->mismatches = 0;
  c->live_compared = 0;
  for (uint32_t t = 0; t < n1 && t < MAX_SAMPLES && c->sizes_ok; ++t) {
    if (!l->seen[t]) continue;
    ++c->live_compared;
    if (memcmp(&l->theta_m[t], &p->theta_m._buffer[t], sizeof(double)) != 0 ||
        memcmp(&l->arm_acc[t], &p->arm_acc._buffer[t], sizeof(double)) != 0 ||
        memcmp(&l->theta_a_encoder[t], &p->theta_a_encoder._buffer[t], sizeof(double)) != 0) {
      ++c->mismatches;
    }
  }
}

static void on_estimate_trial(const ilc_EstimateTrial *e, FILE *out) {
  if (e->plant_id != 0 || e->trial < 0 || e->trial >= MAX_TRIALS) return;
  checks[e->trial].estimate_trial = (int)e->theta_a_hat._length;
  for (uint32_t t = 0; t < e->theta_a_hat._length; ++t) {
    fprintf(out, "E %" PRId32 " %" PRIu32 " %.17g\n", e->trial, t, e->theta_a_hat._buffer[t]);
  }
}

#define TAKE_ALL(reader, Type, handler)                                              \
  do {                                                                               \
    void *samples[16] = {NULL};                                                      \
    dds_sample_info_t infos[16];                                                     \
    for (;;) {                                                                       \
      int n = dds_take((reader), samples, infos, 16, 16);                            \
      if (n <= 0) break;                                                             \
      for (int i = 0; i < n; ++i)                                                    \
        if (infos[i].valid_data) handler((const Type *)samples[i], out);             \
      dds_return_loan((reader), samples, n);                                         \
    }                                                                                \
  } while (0)

int main(int argc, char **argv) {
  long domain = 0, last_trial = 0, timeout_s = 0;
  if (argc != 5 || !parse_long(argv[1], 0, 232, &domain) ||
      !parse_long(argv[2], 0, MAX_TRIALS - 1, &last_trial) ||
      !parse_long(argv[3], 1, 3600, &timeout_s)) {
    fprintf(stderr, "usage: %s DOMAIN LAST_TRIAL(0..%d) TIMEOUT_S OUT_FILE\n", argv[0],
            MAX_TRIALS - 1);
    return 2;
  }
  FILE *out = fopen(argv[4], "w");
  if (out == NULL) {
    fprintf(stderr, "cannot write %s: %s\n", argv[4], strerror(errno));
    return 2;
  }
  dds_entity_t participant = dds_create_participant((dds_domainid_t)domain, NULL, NULL);
  if (participant < 0) {
    fprintf(stderr, "dds_create_participant: %s\n", dds_strretcode(-participant));
    return 1;
  }
  dds_entity_t sensor = make_reader(participant, &ilc_SensorSample_desc, "flexarm/sensor", 0);
  dds_entity_t plant_trial =
      make_reader(participant, &ilc_PlantTrial_desc, "flexarm/plant_trial", 1);
  dds_entity_t estimate_trial =
      make_reader(participant, &ilc_EstimateTrial_desc, "flexarm/estimate_trial", 1);
  printf("cyclone reader on domain %ld: waiting for trials 0 .. %ld (at most %ld s)\n", domain,
         last_trial, timeout_s);
  fflush(stdout);

  const double deadline = now_s() + (double)timeout_s;
  int done = 0;
  int matched = 0;
  while (!done && now_s() < deadline) {
    if (!matched) {
      dds_subscription_matched_status_t a, b, c;
      if (dds_get_subscription_matched_status(sensor, &a) == DDS_RETCODE_OK &&
          dds_get_subscription_matched_status(plant_trial, &b) == DDS_RETCODE_OK &&
          dds_get_subscription_matched_status(estimate_trial, &c) == DDS_RETCODE_OK &&
          a.current_count > 0 && b.current_count > 0 && c.current_count > 0) {
        matched = 1;
        printf("cyclone reader: matched\n");
        fflush(stdout);
      }
    }
    TAKE_ALL(sensor, ilc_SensorSample, on_sensor);
    TAKE_ALL(plant_trial, ilc_PlantTrial, on_plant_trial);
    TAKE_ALL(estimate_trial, ilc_EstimateTrial, on_estimate_trial);
    done = checks[last_trial].plant_trial && checks[last_trial].estimate_trial;
    if (!done) dds_sleepfor(DDS_MSECS(10));
  }
  /* Samples that arrived together with the last record. */
  TAKE_ALL(sensor, ilc_SensorSample, on_sensor);
  fclose(out);

  int ok = 1;
  for (long k = 0; k <= last_trial; ++k) {
    const struct trial_check *c = &checks[k];
    const uint32_t live_count = live[k].seen ? live[k].count : 0;
    printf("trial %ld: plant_trial %s (%" PRIu32 " samples%s), estimate_trial %d samples, "
           "live sensor %" PRIu32 ", %" PRIu32 " compared, %" PRIu32 " differ\n",
           k, c->plant_trial ? "received" : "MISSING", c->samples,
           c->plant_trial && !c->sizes_ok ? ", SIZES WRONG" : "", c->estimate_trial, live_count,
           c->live_compared, c->mismatches);
    if (!c->plant_trial || !c->sizes_ok || c->mismatches != 0 ||
        (uint32_t)c->estimate_trial != c->samples) {
      ok = 0;
    }
  }
  dds_delete(participant);
  printf("%s\n", ok ? "cyclone reader: every trial received intact" : "cyclone reader: FAILED");
  return ok ? 0 : 1;
}
