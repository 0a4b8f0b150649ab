/* A foreign participant for the spy's tests, in plain Cyclone C with a type of its own (probe.idl):
 * - writes probe::Reading on "probe_Readings" (reliable, volatile, deadline 100 ms, automatic liveliness with a
 *   200 ms lease: a SIGSTOP of this process is a missed deadline and lost liveliness) every 20 ms: sensor 7, seq 0, 1,
 * 2, ..., label "reading-<seq>", values {seq, seq / 2, -1.25}, samples {0.5, 1.5, ...} (seq % 3 of them), mood CALM /
 * BUSY / ALARM by seq % 3, where {1.5, -2.25};
 * - writes probe::Tagged (with a union) on "probe_Tagged" with each Reading: id = seq, choice.count = seq;
 * - writes probe::Bare on "probe_Bare" with each Reading (n = seq, note "bare"), its descriptor stripped of its
 *   type information (as a writer without XTypes type lookup announces itself);
 * - writes probe::Changing (mutable, an optional member) on "probe_Changing" with each Reading: id = seq, maybe
 *   = seq / 4 on even seq and absent on odd, name "changing", inner {7, "in"}, history of seq % 2 Inners {1, "h"};
 * - holds a deliberately incompatible pair on "probe_Mismatch": a best-effort volatile writer and a reliable
 *   transient-local reader (RELIABILITY and DURABILITY requested above what is offered);
 * - prints "probe ready pid N" once its entities exist, and runs until SIGTERM / SIGINT (exit 0).
 * Usage: ev4wd-test-probe DOMAIN */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "dds/dds.h"
#include "probe.h"

static volatile sig_atomic_t stop = 0;

static void on_signal(int sig) {
  (void)sig;
  stop = 1;
}

static dds_entity_t check(dds_entity_t e, const char* what) {
  if (e < 0) {
    fprintf(stderr, "probe: %s: %s\n", what, dds_strretcode(e));
    exit(1);
  }
  return e;
}

int main(int argc, char** argv) {
  if (argc != 2) {
    fprintf(stderr, "usage: %s DOMAIN\n", argv[0]);
    return 2;
  }
  signal(SIGTERM, on_signal);
  signal(SIGINT, on_signal);
  const dds_domainid_t domain = (dds_domainid_t)atoi(argv[1]);
  const dds_entity_t pp = check(dds_create_participant(domain, NULL, NULL), "participant");

  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  dds_qset_deadline(q, DDS_MSECS(100));
  dds_qset_liveliness(q, DDS_LIVELINESS_AUTOMATIC, DDS_MSECS(200));
  const dds_entity_t readings = check(dds_create_topic(pp, &probe_Reading_desc, "probe_Readings", q, NULL), "topic");
  const dds_entity_t writer = check(dds_create_writer(pp, readings, q, NULL), "writer");

  const dds_entity_t tagged_topic =
      check(dds_create_topic(pp, &probe_Tagged_desc, "probe_Tagged", NULL, NULL), "topic");
  const dds_entity_t tagged_writer = check(dds_create_writer(pp, tagged_topic, NULL, NULL), "tagged writer");
  const dds_topic_descriptor_t bare_desc = {probe_Bare_desc.m_size,
                                            probe_Bare_desc.m_align,
                                            probe_Bare_desc.m_flagset & ~DDS_TOPIC_XTYPES_METADATA,
                                            probe_Bare_desc.m_nkeys,
                                            probe_Bare_desc.m_typename,
                                            probe_Bare_desc.m_keys,
                                            probe_Bare_desc.m_nops,
                                            probe_Bare_desc.m_ops,
                                            probe_Bare_desc.m_meta,
                                            {NULL, 0},
                                            {NULL, 0},
                                            probe_Bare_desc.restrict_data_representation};
  const dds_entity_t bare_topic = check(dds_create_topic(pp, &bare_desc, "probe_Bare", NULL, NULL), "topic");
  const dds_entity_t bare_writer = check(dds_create_writer(pp, bare_topic, NULL, NULL), "bare writer");
  const dds_entity_t changing_topic =
      check(dds_create_topic(pp, &probe_Changing_desc, "probe_Changing", NULL, NULL), "topic");
  const dds_entity_t changing_writer = check(dds_create_writer(pp, changing_topic, NULL, NULL), "changing writer");
  const dds_entity_t mismatch = check(dds_create_topic(pp, &probe_Reading_desc, "probe_Mismatch", NULL, NULL), "topic");
  dds_qos_t* offered = dds_create_qos();
  dds_qset_reliability(offered, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_durability(offered, DDS_DURABILITY_VOLATILE);
  check(dds_create_writer(pp, mismatch, offered, NULL), "mismatch writer");
  dds_qos_t* requested = dds_create_qos();
  dds_qset_reliability(requested, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(requested, DDS_DURABILITY_TRANSIENT_LOCAL);
  check(dds_create_reader(pp, mismatch, requested, NULL), "mismatch reader");
  dds_delete_qos(q);
  dds_delete_qos(offered);
  dds_delete_qos(requested);

  printf("probe ready pid %d\n", (int)getpid());
  fflush(stdout);
  float samples[3] = {0.5f, 1.5f, 2.5f};
  char label[32];
  for (unsigned long long seq = 0; !stop; ++seq) {
    probe_Reading r;
    memset(&r, 0, sizeof(r));
    r.sensor = 7;
    r.seq = seq;
    snprintf(label, sizeof(label), "reading-%llu", seq);
    r.label = label;
    r.values[0] = (double)seq;
    r.values[1] = (double)seq / 2.0;
    r.values[2] = -1.25;
    r.samples._length = (uint32_t)(seq % 3);
    r.samples._maximum = 3;
    r.samples._buffer = samples;
    r.samples._release = false;
    r.mood = (probe_Mood)(seq % 3);
    r.where.x = 1.5;
    r.where.y = -2.25;
    const dds_return_t rc = dds_write(writer, &r);
    if (rc < 0) {
      fprintf(stderr, "probe: write: %s\n", dds_strretcode(rc));
    }
    probe_Tagged t;
    memset(&t, 0, sizeof(t));
    t.id = (int32_t)seq;
    t.choice._d = 1;
    t.choice._u.count = (int32_t)seq;
    if (dds_write(tagged_writer, &t) < 0) {
      fprintf(stderr, "probe: write Tagged failed\n");
    }
    probe_Changing c;
    memset(&c, 0, sizeof(c));
    double maybe = (double)seq / 4.0;
    probe_Inner history[1] = {{1, "h"}};
    c.id = (int32_t)seq;
    c.maybe = (seq % 2 == 0) ? &maybe : NULL;
    c.name = "changing";
    c.inner.level = 7;
    c.inner.tag = "in";
    c.history._length = (uint32_t)(seq % 2);
    c.history._maximum = 1;
    c.history._buffer = history;
    c.history._release = false;
    if (dds_write(changing_writer, &c) < 0) {
      fprintf(stderr, "probe: write Changing failed\n");
    }
    probe_Bare b;
    b.n = (int32_t)seq;
    b.note = "bare";
    if (dds_write(bare_writer, &b) < 0) {
      fprintf(stderr, "probe: write Bare failed\n");
    }
    dds_sleepfor(DDS_MSECS(20));
  }
  dds_delete(pp);
  return 0;
}
