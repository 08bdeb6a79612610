/* quad_cyclone_reader: another vendor's reader of the system's topics. A plain Cyclone DDS (C API)
 * program whose types are generated at build time by Cyclone's idlc from the project's own idl/,
 * nothing of Fast DDS or of the services linked in. It reads every topic of one vehicle for a
 * while, checks what it decodes and prints what it read, so that a test can tell that a tool of
 * another DDS stack, built from the same IDL, still reads the topics (docs/architecture.md, IDL
 * contract). Without DDS-Security: run the services with --insecure.
 *
 * stdout at exit, one key=value a line, for each topic T of
 * {vehicle_state, control_command, swap_request, controller_status, plant_report}:
 *   T_samples=   valid samples read
 *   T_invalid=   samples read whose contents fail the check below
 * and vehicle_state_seq_min=, vehicle_state_seq_max=.
 * Checks: the vehicle id is --vehicle's; VehicleState: x and u_applied finite, flags of the
 * four STATE_FLAG_* bits, sim_time_s = seq * dt for one dt >= 0 over all states;
 * ControlCommand: u finite; SwapRequest and ControllerStatus: a law name "classic" or
 * "modified"; PlantReport: at most 512 loop samples, sim_time_s finite and >= 0.
 * It reads until --seconds have passed or SIGINT or SIGTERM comes, whichever is first.
 * Exit 0; 2 for bad usage; 1 for a DDS error. */

#include <dds/dds.h>
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "control_command.h"
#include "controller_swap.h"
#include "plant_report.h"
#include "vehicle_state.h"

enum { kTopics = 5 };

typedef bool (*check_fn)(const void* sample, uint32_t vehicle);

static bool finite_all(const double* v, size_t n) {
  for (size_t i = 0; i < n; ++i) {
    if (!isfinite(v[i])) return false;
  }
  return true;
}

static bool law_name(const char* s) {
  return strcmp(s, "classic") == 0 || strcmp(s, "modified") == 0;
}

static volatile sig_atomic_t g_stop;
static void on_stop_signal(int sig) {
  (void)sig;
  g_stop = 1;
}

static uint64_t g_seq_min, g_seq_max;
static bool g_seq_seen;
static double g_dt; /* sim_time_s / seq of the first state with seq > 0 [s]; 0 until then */

static bool check_state(const void* p, uint32_t vehicle) {
  const quad_msg_VehicleState* s = p;
  if (s->vehicle_id != vehicle || !finite_all(s->x, 12) || !finite_all(s->u_applied, 4) ||
      !isfinite(s->sim_time_s) || s->sim_time_s < 0 || s->flags > 15) {
    return false;
  }
  /* sim_time_s = seq * dt for one dt (the fields around seq decoded where they belong). */
  if (s->seq > 0) {
    const double dt = s->sim_time_s / (double)s->seq;
    if (g_dt == 0) g_dt = dt;
    if (!(dt > 0) || fabs(dt - g_dt) > 1e-9 * g_dt) return false;
  } else if (s->sim_time_s != 0) {
    return false;
  }
  if (!g_seq_seen || s->seq < g_seq_min) g_seq_min = s->seq;
  if (!g_seq_seen || s->seq > g_seq_max) g_seq_max = s->seq;
  g_seq_seen = true;
  return true;
}

static bool check_control(const void* p, uint32_t vehicle) {
  const quad_msg_ControlCommand* c = p;
  return c->vehicle_id == vehicle && finite_all(c->u, 4);
}

static bool check_swap(const void* p, uint32_t vehicle) {
  const quad_msg_SwapRequest* r = p;
  return r->vehicle_id == vehicle && law_name(r->controller);
}

static bool check_status(const void* p, uint32_t vehicle) {
  const quad_msg_ControllerStatus* s = p;
  return s->vehicle_id == vehicle && law_name(s->active_controller);
}

static bool check_report(const void* p, uint32_t vehicle) {
  const quad_msg_PlantReport* r = p;
  return r->vehicle_id == vehicle && r->samples._length <= 512 && isfinite(r->sim_time_s) &&
         r->sim_time_s >= 0;
}

struct topic {
  const char* key;  /* in the output */
  const char* name; /* DDS topic */
  const dds_topic_descriptor_t* desc;
  bool reliable;  /* as the topic's writers (deploy/dds/quad_qos.xml) */
  bool exclusive; /* EXCLUSIVE ownership (quad/control_command) */
  check_fn check;
  dds_entity_t reader;
  unsigned long long valid, invalid;
};

static int usage(const char* why) {
  if (why != NULL) fprintf(stderr, "quad_cyclone_reader: %s\n", why);
  fprintf(stderr,
          "quad_cyclone_reader: reads every topic of one vehicle with Cyclone DDS\n"
          "usage: quad_cyclone_reader [--domain N] [--vehicle ID] [--seconds S]\n"
          "  --domain N    DDS domain id, [0, 232] (default 0)\n"
          "  --vehicle ID  vehicle id, [1, 4294967295] (default 1); reads its partition\n"
          "                quad_vehicle_<ID>\n"
          "  --seconds S   how long to read, (0, 600] (default 5)\n");
  return why != NULL ? 2 : 0;
}

static bool parse(const char* text, double lo, double hi, double* out) {
  char* end = NULL;
  errno = 0;
  const double v = strtod(text, &end);
  if (errno != 0 || end == text || *end != '\0' || !(v >= lo && v <= hi)) return false;
  *out = v;
  return true;
}

int main(int argc, char** argv) {
  double domain = 0, vehicle = 1, seconds = 5;
  for (int i = 1; i < argc; ++i) {
    if (strcmp(argv[i], "--help") == 0) return usage(NULL);
    if (i + 1 >= argc) return usage("every option takes a value (see --help)");
    const char* v = argv[++i];
    if (strcmp(argv[i - 1], "--domain") == 0) {
      if (!parse(v, 0, 232, &domain) || domain != floor(domain)) {
        return usage("--domain: an integer in [0, 232]");
      }
    } else if (strcmp(argv[i - 1], "--vehicle") == 0) {
      if (!parse(v, 1, 4294967295.0, &vehicle) || vehicle != floor(vehicle)) {
        return usage("--vehicle: an integer in [1, 4294967295]");
      }
    } else if (strcmp(argv[i - 1], "--seconds") == 0) {
      if (!parse(v, 1e-3, 600, &seconds)) return usage("--seconds: seconds in (0, 600]");
    } else {
      fprintf(stderr, "quad_cyclone_reader: unknown option %s\n", argv[i - 1]);
      return usage("see --help");
    }
  }
  const uint32_t vid = (uint32_t)vehicle;
  struct topic topics[kTopics] = {
      {"vehicle_state", "quad/vehicle_state", &quad_msg_VehicleState_desc, false, false,
       check_state, 0, 0, 0},
      {"control_command", "quad/control_command", &quad_msg_ControlCommand_desc, false, true,
       check_control, 0, 0, 0},
      {"swap_request", "quad/swap_request", &quad_msg_SwapRequest_desc, true, false, check_swap, 0,
       0, 0},
      {"controller_status", "quad/controller_status", &quad_msg_ControllerStatus_desc, true, false,
       check_status, 0, 0, 0},
      {"plant_report", "quad/plant_report", &quad_msg_PlantReport_desc, true, false, check_report,
       0, 0, 0},
  };

  const dds_entity_t participant = dds_create_participant((dds_domainid_t)domain, NULL, NULL);
  if (participant < 0) {
    fprintf(stderr, "quad_cyclone_reader: dds_create_participant: %s\n",
            dds_strretcode(participant));
    return 1;
  }
  char partition[32];
  snprintf(partition, sizeof partition, "quad_vehicle_%u", vid);
  const char* partitions[] = {partition};
  dds_qos_t* sub_qos = dds_create_qos();
  dds_qset_partition(sub_qos, 1, partitions);
  const dds_entity_t subscriber = dds_create_subscriber(participant, sub_qos, NULL);
  dds_delete_qos(sub_qos);
  const dds_entity_t waitset = dds_create_waitset(participant);
  int rc = 0;
  for (int i = 0; i < kTopics && subscriber >= 0 && waitset >= 0; ++i) {
    const dds_entity_t topic =
        dds_create_topic(participant, topics[i].desc, topics[i].name, NULL, NULL);
    dds_qos_t* qos = dds_create_qos();
    dds_qset_reliability(
        qos, topics[i].reliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT,
        DDS_MSECS(100));
    dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 64);
    if (topics[i].exclusive) dds_qset_ownership(qos, DDS_OWNERSHIP_EXCLUSIVE);
    topics[i].reader = topic < 0 ? topic : dds_create_reader(subscriber, topic, qos, NULL);
    dds_delete_qos(qos);
    if (topics[i].reader < 0 || dds_waitset_attach(waitset, topics[i].reader, i) < 0) {
      fprintf(stderr, "quad_cyclone_reader: cannot read %s: %s\n", topics[i].name,
              dds_strretcode(topics[i].reader));
      rc = 1;
    }
    if (topics[i].reader >= 0) dds_set_status_mask(topics[i].reader, DDS_DATA_AVAILABLE_STATUS);
  }
  if (subscriber < 0 || waitset < 0) rc = 1;

  signal(SIGINT, on_stop_signal);
  signal(SIGTERM, on_stop_signal);
  const dds_time_t end = dds_time() + (dds_duration_t)(seconds * 1e9);
  while (rc == 0 && !g_stop && dds_time() < end) {
    dds_attach_t triggered[kTopics];
    /* Wake at least every 100 ms to see a stop signal. */
    const dds_time_t slice = dds_time() + DDS_MSECS(100);
    const dds_return_t n =
        dds_waitset_wait_until(waitset, triggered, kTopics, slice < end ? slice : end);
    if (n < 0) {
      fprintf(stderr, "quad_cyclone_reader: dds_waitset_wait: %s\n", dds_strretcode(n));
      rc = 1;
      break;
    }
    for (int t = 0; t < kTopics; ++t) {
      for (;;) {
        void* samples[16] = {NULL};
        dds_sample_info_t infos[16];
        const dds_return_t got = dds_take(topics[t].reader, samples, infos, 16, 16);
        if (got <= 0) break;
        for (int k = 0; k < got; ++k) {
          if (!infos[k].valid_data) continue;
          if (topics[t].check(samples[k], vid)) {
            ++topics[t].valid;
          } else {
            ++topics[t].invalid;
          }
        }
        dds_return_loan(topics[t].reader, samples, got);
      }
    }
  }
  for (int t = 0; t < kTopics; ++t) {
    printf("%s_samples=%llu\n%s_invalid=%llu\n", topics[t].key, topics[t].valid, topics[t].key,
           topics[t].invalid);
  }
  printf("vehicle_state_seq_min=%llu\nvehicle_state_seq_max=%llu\n", (unsigned long long)g_seq_min,
         (unsigned long long)g_seq_max);
  dds_delete(participant);
  return rc;
}
