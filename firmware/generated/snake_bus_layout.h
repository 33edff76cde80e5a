/* snake_bus_layout.h: the scan layout of snakeneat/snake_bus.dbc, written by snakeneat.export.bus_codec; do not edit. */
#ifndef SNAKE_BUS_LAYOUT_H
#define SNAKE_BUS_LAYOUT_H

#define SNAKE_BUS_LIDAR_SEGMENTS (40u)  /* LIDAR_SEG frames a scan: seg_idx 0..39 */
#define SNAKE_BUS_LIDAR_RANGES_PER_SEGMENT (3u)

#endif
