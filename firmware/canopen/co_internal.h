/* co_internal.h -- shared by the CiA 301 modules co_node.c, co_sdo.c, co_pdo.c;
 * not part of the public API. */
#ifndef CO_INTERNAL_H
#define CO_INTERNAL_H

#include "co_node.h"

void co_sdo_init(co_node_t *node);
void co_sdo_rx(co_node_t *node, const co_frame_t *frame);
void co_sdo_process(co_node_t *node);
void co_pdo_init(co_node_t *node);
void co_pdo_rx(co_node_t *node, unsigned n, const co_frame_t *frame);
void co_pdo_sync(co_node_t *node);
void co_pdo_process(co_node_t *node);
void co_pdo_start(co_node_t *node);
/* The valid RPDO received on identifier id, if any. */
bool co_pdo_rpdo_of(const co_node_t *node, uint32_t id, unsigned *n);
/* Checks a write to a PDO communication or mapping entry (0 or abort code). */
uint32_t co_pdo_check_write(co_node_t *node, const co_od_entry_t *e, uint32_t value);
void co_pdo_written(co_node_t *node, const co_od_entry_t *e);
void co_node_send(co_node_t *node, const co_frame_t *frame);
/* Restricted CAN-IDs (CiA 301 7.3.5) cannot carry a PDO or EMCY. */
bool co_cob_restricted(uint32_t id);


#endif /* CO_INTERNAL_H */
