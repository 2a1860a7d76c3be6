/* cyclone_cloud RELIABILITY POINT_STEP HEIGHT X0 Y0 DURATION_S — a Cyclone DDS 0.10 lidar
 * driver and localizer for dozer-mapping.
 *
 * Publishes on rt/dozer/state/vehicle (best effort) VehicleStates at 100 Hz: V at (X0, Y0, 0) in
 * I, level, facing +x, LOC_OK, small covariance, blade edge e at (X0+2.5, Y0, HEIGHT+0.5); and on rt/dozer/lidar/points (RELIABILITY
 * "reliable" or "best_effort") PointCloud2s at 10 Hz in frame "s" (intake.frame_id) of a flat
 * ground at z = HEIGHT [m] in I: x from X0+3 to X0+12 m, y from Y0-2 to Y0+2 m, 0.1 m apart.
 * Fields x, y, z, intensity (float32); POINT_STEP 32 adds t (float32, 0) and 12 bytes padding.
 * Every 7th point is NaN (is_dense false), as drivers send missing returns.
 * The points are expressed in s through the mount X_VS of config/machine/dh13k.yaml (p_VS_V
 * (0.8, 0, 1.3) m, pitched 25° down): the map can only be at HEIGHT when dozer-mapping decoded
 * every field as sent. Waits (at most 10 s) until dozer-mapping's readers are matched; exits 3
 * when they never are. Prints "matched" and at the end "sent CLOUDS STATES". */
#include <math.h>

#include "cyclone_common.h"
#include "dozer_msgs/msg/VehicleState.h"
#include "sensor_msgs/msg/PointCloud2.h"

static const double kMountX = 0.8, kMountZ = 1.3, kPitch = 0.436332312998582;

static void stamp(builtin_interfaces_msg_Time* t, double s) {
  t->sec = (int32_t)floor(s);
  t->nanosec = (uint32_t)((s - floor(s)) * 1e9);
  if (t->nanosec >= 1000000000u) t->nanosec = 999999999u;
}

static int matched(dds_entity_t writer) {
  dds_publication_matched_status_t st;
  return dds_get_publication_matched_status(writer, &st) == DDS_RETCODE_OK && st.current_count > 0;
}

int main(int argc, char** argv) {
  if (argc != 7) {
    fprintf(stderr, "usage: cyclone_cloud reliable|best_effort 16|32 HEIGHT X0 Y0 DURATION_S\n");
    return 2;
  }
  const int reliable = strcmp(argv[1], "reliable") == 0;
  const uint32_t step = (uint32_t)atoi(argv[2]);
  const double height = atof(argv[3]), x0 = atof(argv[4]), y0 = atof(argv[5]), duration = atof(argv[6]);
  if ((!reliable && strcmp(argv[1], "best_effort") != 0) || (step != 16 && step != 32)) {
    fprintf(stderr, "bad arguments\n");
    return 2;
  }
  setvbuf(stdout, NULL, _IOLBF, 0);

  dds_entity_t participant = dds_create_participant(DOZER_DOMAIN, NULL, NULL);
  if (participant < 0) {
    fprintf(stderr, "dds_create_participant: %s\n", dds_strretcode(-participant));
    return 2;
  }
  dds_entity_t cloud_topic = ros_topic(participant, &sensor_msgs_msg_PointCloud2_desc,
                                       "sensor_msgs::msg::dds_::PointCloud2_", "rt/dozer/lidar/points");
  dds_entity_t state_topic = ros_topic(participant, &dozer_msgs_msg_VehicleState_desc,
                                       "dozer_msgs::msg::dds_::VehicleState_", "rt/dozer/state/vehicle");
  dds_qos_t* qos = dds_create_qos();
  dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 5);
  if (reliable) {
    dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  } else {
    dds_qset_reliability(qos, DDS_RELIABILITY_BEST_EFFORT, 0);
  }
  dds_entity_t clouds = dds_create_writer(participant, cloud_topic, qos, NULL);
  dds_qset_reliability(qos, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 50);
  dds_entity_t states = dds_create_writer(participant, state_topic, qos, NULL);
  dds_delete_qos(qos);
  if (clouds < 0 || states < 0) {
    fprintf(stderr, "dds_create_writer failed\n");
    return 2;
  }
  const double wait_end = mono_now() + 10.0;
  while (!(matched(clouds) && matched(states))) {
    if (mono_now() > wait_end) {
      fprintf(stderr, "dozer-mapping's readers not matched within 10 s\n");
      return 3;
    }
    dds_sleepfor(DDS_MSECS(20));
  }
  printf("matched\n");

  /* The cloud: the same points every frame. */
  enum { NX = 91, NY = 41 };
  const uint32_t n = NX * NY;
  uint8_t* data = calloc(n, step);
  const float nan = NAN;
  const double c = cos(kPitch), s = sin(kPitch);
  for (uint32_t k = 0; k < n; ++k) {
    const double xv = 3.0 + 0.1 * (double)(k / NY), yv = -2.0 + 0.1 * (double)(k % NY);
    const double dx = xv - kMountX, dy = yv, dz = height - kMountZ;  /* V = I up to (x0, y0) */
    float p[5] = {(float)(c * dx - s * dz), (float)dy, (float)(s * dx + c * dz), 100.0f, 0.0f};
    if (k % 7 == 3) p[0] = p[1] = p[2] = nan;
    memcpy(data + (size_t)k * step, p, step == 32 ? sizeof p : 4 * sizeof(float));
  }
  sensor_msgs_msg_PointField fields[5] = {
      {"x", 0, 7, 1}, {"y", 4, 7, 1}, {"z", 8, 7, 1}, {"intensity", 12, 7, 1}, {"t", 16, 7, 1}};
  sensor_msgs_msg_PointCloud2 cloud;
  memset(&cloud, 0, sizeof cloud);
  cloud.header.frame_id = "s";
  cloud.height = 1;
  cloud.width = n;
  cloud.fields._buffer = fields;
  cloud.fields._length = cloud.fields._maximum = step == 32 ? 5 : 4;
  cloud.is_bigendian = false;
  cloud.point_step = step;
  cloud.row_step = n * step;
  cloud.data._buffer = data;
  cloud.data._length = cloud.data._maximum = n * step;
  cloud.is_dense = false;

  dozer_msgs_msg_VehicleState state;
  memset(&state, 0, sizeof state);
  state.header.frame_id = "I";
  state.pose_IV.position.x = x0;
  state.pose_IV.position.y = y0;
  state.pose_IV.orientation.w = 1.0;
  state.pose_IE.position.x = x0 + 2.5;
  state.pose_IE.position.y = y0;
  /* The blade lifted 0.5 m: its self-filter box (machine file boxes_E, down to 0.15 m below e)
   * then leaves the ground in front of it visible, so the path from e has no gap. */
  state.pose_IE.position.z = height + 0.5;
  state.pose_IE.orientation.w = 1.0;
  for (int i = 0; i < 6; ++i) state.pose_covariance[7 * i] = i < 3 ? 1e-4 : 1e-6;
  state.gnss_quality = 4;
  state.localization_status = 2;

  unsigned sent_clouds = 0, sent_states = 0;
  const double end = mono_now() + duration;
  for (unsigned tick = 0; mono_now() < end; ++tick) {
    const double now = wall_now();
    stamp(&state.header.stamp, now);
    state.seq = tick;
    if (dds_write(states, &state) == DDS_RETCODE_OK) ++sent_states;
    if (tick % 10 == 5) {  /* 10 Hz, stamped between two published states */
      stamp(&cloud.header.stamp, now - 0.03);
      if (dds_write(clouds, &cloud) == DDS_RETCODE_OK) ++sent_clouds;
    }
    dds_sleepfor(DDS_MSECS(10));
  }
  /* Let a reliable writer's last samples be acknowledged before the participant goes. */
  if (reliable) dds_wait_for_acks(clouds, DDS_SECS(2));
  printf("sent %u %u\n", sent_clouds, sent_states);
  free(data);
  dds_delete(participant);
  return 0;
}
