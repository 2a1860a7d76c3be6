/* cyclone_listen DURATION_S OUT_DIR — a Cyclone DDS 0.10 subscriber of dozer-mapping's output.
 *
 * Readers (QoS as DESIGN §5 / deploy/fastdds/loopback.xml): rt/dozer/map/tiles (reliable,
 * transient-local, keep last 1 per tile) and rt/dozer/reference/nominal_path (reliable,
 * transient-local, keep last 1). For every sample one line on stdout:
 *   tile IX IY EPOCH REVISION ENCODING BYTES CHECKSUM CRC_OK ORIGIN_X ORIGIN_Y RESOLUTION CELLS_X CELLS_Y
 *   (CRC_OK: 1 when the CRC-32C over data, computed here, equals CHECKSUM)
 *   path SEQ VALID SEGMENTS START_Z G0 FRAME_ID INVALID_REASON ("-" when empty; the rest of the line)
 * and each tile's data goes to OUT_DIR/tile_IX_IY_REVISION.bin for the test to decode. */
#include <inttypes.h>

#include "cyclone_common.h"
#include "dozer_msgs/msg/MapTile.h"
#include "dozer_msgs/msg/NominalPath.h"

#define MAX_SAMPLES 64

int main(int argc, char** argv) {
  if (argc != 3) {
    fprintf(stderr, "usage: cyclone_listen DURATION_S OUT_DIR\n");
    return 2;
  }
  const double duration = atof(argv[1]);
  const char* out_dir = argv[2];
  setvbuf(stdout, NULL, _IOLBF, 0);

  dds_entity_t participant = dds_create_participant(DOZER_DOMAIN, NULL, NULL);
  if (participant < 0) {
    fprintf(stderr, "dds_create_participant: %s\n", dds_strretcode(-participant));
    return 2;
  }
  dds_entity_t tiles_topic =
      ros_topic(participant, &dozer_msgs_msg_MapTile_desc, "dozer_msgs::msg::dds_::MapTile_", "rt/dozer/map/tiles");
  dds_entity_t path_topic = ros_topic(participant, &dozer_msgs_msg_NominalPath_desc,
                                      "dozer_msgs::msg::dds_::NominalPath_", "rt/dozer/reference/nominal_path");
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(qos, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
  dds_entity_t tiles = dds_create_reader(participant, tiles_topic, qos, NULL);
  dds_entity_t paths = dds_create_reader(participant, path_topic, qos, NULL);
  dds_delete_qos(qos);
  if (tiles < 0 || paths < 0) {
    fprintf(stderr, "dds_create_reader failed\n");
    return 2;
  }
  printf("listening\n");

  void* samples[MAX_SAMPLES];
  dds_sample_info_t infos[MAX_SAMPLES];
  const double end = mono_now() + duration;
  while (mono_now() < end) {
    memset(samples, 0, sizeof samples);
    dds_return_t n = dds_take(tiles, samples, infos, MAX_SAMPLES, MAX_SAMPLES);
    for (dds_return_t i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      const dozer_msgs_msg_MapTile* t = samples[i];
      const uint32_t crc = crc32c_bitwise(t->data._buffer, t->data._length);
      printf("tile %d %d %" PRIu32 " %" PRIu64 " %u %" PRIu32 " %" PRIu32 " %d %.4f %.4f %.4f %u %u\n",
             t->tile_ix, t->tile_iy, t->map_epoch, t->revision, (unsigned)t->encoding, t->data._length,
             t->checksum, crc == t->checksum ? 1 : 0, t->origin_x, t->origin_y, (double)t->resolution,
             (unsigned)t->cells_x, (unsigned)t->cells_y);
      char path[4096];
      snprintf(path, sizeof path, "%s/tile_%d_%d_%" PRIu64 ".bin", out_dir, t->tile_ix, t->tile_iy, t->revision);
      FILE* f = fopen(path, "wb");
      if (f != NULL) {
        fwrite(t->data._buffer, 1, t->data._length, f);
        fclose(f);
      }
    }
    if (n > 0) dds_return_loan(tiles, samples, n);

    memset(samples, 0, sizeof samples);
    n = dds_take(paths, samples, infos, MAX_SAMPLES, MAX_SAMPLES);
    for (dds_return_t i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      const dozer_msgs_msg_NominalPath* p = samples[i];
      printf("path %" PRIu64 " %d %" PRIu32 " %.6f %.6f %s %s\n", p->seq, p->valid ? 1 : 0, p->segments._length,
             p->start_z, p->segments._length > 0 ? p->segments._buffer[0].g0 : 0.0,
             p->header.frame_id != NULL && p->header.frame_id[0] != '\0' ? p->header.frame_id : "-",
             p->invalid_reason[0] != '\0' ? p->invalid_reason : "-");
    }
    if (n > 0) dds_return_loan(paths, samples, n);
    dds_sleepfor(DDS_MSECS(20));
  }
  dds_delete(participant);
  printf("done\n");
  return 0;
}
