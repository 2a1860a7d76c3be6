/* Shared by the Cyclone DDS peers of the interop test (C, Cyclone DDS 0.10 C API).
 *
 * Topics and types are those of ROS 2 / dozer: topic "rt/dozer/...", type name
 * "pkg::msg::dds_::Name_". idlc names a type after its IDL scope ("dozer_msgs::msg::MapTile"),
 * so each topic is created from a copy of the idlc descriptor with the ROS 2 type name, which
 * is what rmw_cyclonedds registers too. Discovery matches on that name: dozer announces no
 * type information (docs/interop.md). */
#ifndef DOZER_INTEROP_CYCLONE_COMMON_H
#define DOZER_INTEROP_CYCLONE_COMMON_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "dds/dds.h"

#define DOZER_DOMAIN 42

/* A topic of `desc`'s type under the ROS 2 type name. The descriptor copy lives for the process. */
static inline dds_entity_t ros_topic(dds_entity_t participant, const dds_topic_descriptor_t* desc,
                              const char* ros_type_name, const char* topic_name) {
  dds_topic_descriptor_t* copy = malloc(sizeof *copy);
  if (copy == NULL) abort();
  memcpy(copy, desc, sizeof *copy);
  copy->m_typename = ros_type_name;
  dds_entity_t topic = dds_create_topic(participant, copy, topic_name, NULL, NULL);
  if (topic < 0) {
    fprintf(stderr, "dds_create_topic %s: %s\n", topic_name, dds_strretcode(-topic));
    exit(2);
  }
  return topic;
}

/* Wall clock [s], the clock of ROS 2 header stamps and of dozer's. */
static inline double wall_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static inline double mono_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* CRC-32C (Castagnoli, reflected 0x82F63B78, init and final xor 0xFFFFFFFF), bitwise: written
 * here from the definition so the check does not share code with common/maptile. */
static inline uint32_t crc32c_bitwise(const uint8_t* p, size_t n) {
  uint32_t crc = 0xFFFFFFFFu;
  for (size_t i = 0; i < n; ++i) {
    crc ^= p[i];
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0x82F63B78u & (0u - (crc & 1u)));
  }
  return crc ^ 0xFFFFFFFFu;
}

#endif
