/**
 * @file frac_xcp.h
 * @brief ASAM XCP 1.x slave protocol layer: command packets in, response packets out, DAQ sampling.
 *
 * Transport independent: frac_xcp_command() takes one command packet (CTO) and writes the response
 * packet; frac_xcp_daq_event() samples the running DAQ lists and hands each DTO packet to the port.
 * The XCP-on-CAN(-FD) framing (IDs, DLC padding) lives in frac_xcp_can.h. docs/xcp.md is the
 * specification: command subset, packet layouts, protection, the calibration-write protocol,
 * DAQ sizing, costs.
 *
 * Portable C99: no OS header, no heap, no float, no global mutable state. Everything the slave
 * remembers lives in a caller-owned frac_xcp; what it may touch is injected:
 *
 *  - the address map (frac_xcp_region table): the ONLY memory a master can name. Every SET_MTA,
 *    UPLOAD, SHORT_UPLOAD, BUILD_CHECKSUM, DOWNLOAD and WRITE_DAQ range is checked against it;
 *    no master-supplied address is ever dereferenced;
 *  - the DAQ memory: a caller-provided static array of frac_xcp_daq_cell (8 bytes each, one per
 *    DAQ list, ODT and ODT entry); running out is ERR_MEMORY_OVERFLOW;
 *  - the port hooks (frac_xcp_port): DTO transmit, seed and key, validate_and_commit (the only
 *    way a write reaches memory), page copy and switch, persistence to non-volatile memory.
 *
 * Byte order of every multi-byte field: Intel (little endian); address granularity: byte.
 * Address extension: 0 only (any other value is ERR_OUT_OF_RANGE).
 *
 * Time: frac_xcp_command() gets the caller's monotonic microsecond clock (GET_DAQ_CLOCK);
 * frac_xcp_daq_event() gets the DTO timestamp (4 bytes, 1 us per tick). The core never calls
 * back for the time.
 */
#ifndef FRAC_XCP_H
#define FRAC_XCP_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ------------------------------------------------------------------------ */
/* Sizes                                                                     */
/* ------------------------------------------------------------------------ */

/** Largest CTO/DTO the core builds or reads: one CAN FD frame. The response buffer holds this many bytes. */
#define FRAC_XCP_PACKET_MAX 64u
/** Smallest MAX_CTO / MAX_DTO the protocol allows (classic CAN). */
#define FRAC_XCP_PACKET_MIN 8u
/** Longest seed the port may return; longest key accepted by UNLOCK. */
#define FRAC_XCP_SEED_MAX 32u
#define FRAC_XCP_KEY_MAX 32u
/** Largest total number of ODTs: PIDs 0..0xFB are ODTs, 0xFC..0xFF are CTO packet identifiers. */
#define FRAC_XCP_ODT_MAX 252u
/** The one event channel: the control step. */
#define FRAC_XCP_EVENT_CONTROL_STEP 0u
#define FRAC_XCP_EVENT_COUNT 1u
/** DTO timestamp: 4 bytes, little endian, first ODT of a list, 1 us per tick. */
#define FRAC_XCP_TIMESTAMP_BYTES 4u

/* ------------------------------------------------------------------------ */
/* Protocol constants (ASAM MCD-1 XCP 1.x)                                   */
/* ------------------------------------------------------------------------ */

/** Packet identifiers of slave-to-master CTOs. */
#define FRAC_XCP_PID_RES 0xFFu
#define FRAC_XCP_PID_ERR 0xFEu
#define FRAC_XCP_PID_EV 0xFDu

/** Command codes handled (any other is ERR_CMD_UNKNOWN). */
#define FRAC_XCP_CMD_CONNECT 0xFFu
#define FRAC_XCP_CMD_DISCONNECT 0xFEu
#define FRAC_XCP_CMD_GET_STATUS 0xFDu
#define FRAC_XCP_CMD_SYNCH 0xFCu
#define FRAC_XCP_CMD_GET_COMM_MODE_INFO 0xFBu
#define FRAC_XCP_CMD_GET_ID 0xFAu
#define FRAC_XCP_CMD_SET_REQUEST 0xF9u
#define FRAC_XCP_CMD_GET_SEED 0xF8u
#define FRAC_XCP_CMD_UNLOCK 0xF7u
#define FRAC_XCP_CMD_SET_MTA 0xF6u
#define FRAC_XCP_CMD_UPLOAD 0xF5u
#define FRAC_XCP_CMD_SHORT_UPLOAD 0xF4u
#define FRAC_XCP_CMD_BUILD_CHECKSUM 0xF3u
#define FRAC_XCP_CMD_DOWNLOAD 0xF0u
#define FRAC_XCP_CMD_SHORT_DOWNLOAD 0xEDu
#define FRAC_XCP_CMD_SET_CAL_PAGE 0xEBu
#define FRAC_XCP_CMD_GET_CAL_PAGE 0xEAu
#define FRAC_XCP_CMD_GET_PAG_PROCESSOR_INFO 0xE9u
#define FRAC_XCP_CMD_COPY_CAL_PAGE 0xE4u
#define FRAC_XCP_CMD_CLEAR_DAQ_LIST 0xE3u
#define FRAC_XCP_CMD_SET_DAQ_PTR 0xE2u
#define FRAC_XCP_CMD_WRITE_DAQ 0xE1u
#define FRAC_XCP_CMD_SET_DAQ_LIST_MODE 0xE0u
#define FRAC_XCP_CMD_GET_DAQ_LIST_MODE 0xDFu
#define FRAC_XCP_CMD_START_STOP_DAQ_LIST 0xDEu
#define FRAC_XCP_CMD_START_STOP_SYNCH 0xDDu
#define FRAC_XCP_CMD_GET_DAQ_CLOCK 0xDCu
#define FRAC_XCP_CMD_GET_DAQ_PROCESSOR_INFO 0xDAu
#define FRAC_XCP_CMD_GET_DAQ_RESOLUTION_INFO 0xD9u
#define FRAC_XCP_CMD_GET_DAQ_EVENT_INFO 0xD7u
#define FRAC_XCP_CMD_FREE_DAQ 0xD6u
#define FRAC_XCP_CMD_ALLOC_DAQ 0xD5u
#define FRAC_XCP_CMD_ALLOC_ODT 0xD4u
#define FRAC_XCP_CMD_ALLOC_ODT_ENTRY 0xD3u

/** Error codes (second byte of an ERR packet). */
#define FRAC_XCP_ERR_CMD_SYNCH 0x00u
#define FRAC_XCP_ERR_CMD_BUSY 0x10u
#define FRAC_XCP_ERR_DAQ_ACTIVE 0x11u
#define FRAC_XCP_ERR_CMD_UNKNOWN 0x20u
#define FRAC_XCP_ERR_CMD_SYNTAX 0x21u
#define FRAC_XCP_ERR_OUT_OF_RANGE 0x22u
#define FRAC_XCP_ERR_WRITE_PROTECTED 0x23u
#define FRAC_XCP_ERR_ACCESS_DENIED 0x24u
#define FRAC_XCP_ERR_ACCESS_LOCKED 0x25u
#define FRAC_XCP_ERR_PAGE_NOT_VALID 0x26u
#define FRAC_XCP_ERR_MODE_NOT_VALID 0x27u
#define FRAC_XCP_ERR_SEGMENT_NOT_VALID 0x28u
#define FRAC_XCP_ERR_SEQUENCE 0x29u
#define FRAC_XCP_ERR_DAQ_CONFIG 0x2Au
#define FRAC_XCP_ERR_MEMORY_OVERFLOW 0x30u
#define FRAC_XCP_ERR_GENERIC 0x31u
#define FRAC_XCP_ERR_RESOURCE_TEMPORARY_NOT_ACCESSIBLE 0x33u

/** Resources (CONNECT RESOURCE byte, protection status, GET_SEED resource). */
#define FRAC_XCP_RES_CALPAG 0x01u
#define FRAC_XCP_RES_DAQ 0x04u
#define FRAC_XCP_RES_ALL (FRAC_XCP_RES_CALPAG | FRAC_XCP_RES_DAQ)

/** BUILD_CHECKSUM type: XCP_CRC_16_CITT = CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, xor-out 0). */
#define FRAC_XCP_CHECKSUM_CRC_16_CITT 0x08u
/** CRC-16/CCITT-FALSE of the ASCII bytes "123456789" (the catalogue check value). */
#define FRAC_XCP_CRC16_CHECK 0x29B1u

/** Calibration pages of segment 0 (the only segment). */
#define FRAC_XCP_PAGE_WORKING 0u   /**< RAM: what DOWNLOAD changes (through validate_and_commit) */
#define FRAC_XCP_PAGE_REFERENCE 1u /**< flash: read-only */

/** GET_DAQ_EVENT_INFO / GET_DAQ_RESOLUTION_INFO time units (ASAM codes). */
#define FRAC_XCP_UNIT_1US 3u
#define FRAC_XCP_UNIT_1MS 6u

/** SET_DAQ_LIST_MODE mode bit: timestamp in the first ODT of the list. */
#define FRAC_XCP_DAQ_MODE_TIMESTAMP 0x10u

/* ------------------------------------------------------------------------ */
/* What the port injects                                                     */
/* ------------------------------------------------------------------------ */

/** frac_xcp_region.access bits. */
#define FRAC_XCP_ACCESS_READ 0x01u  /**< UPLOAD, SHORT_UPLOAD, BUILD_CHECKSUM */
#define FRAC_XCP_ACCESS_WRITE 0x02u /**< DOWNLOAD, SHORT_DOWNLOAD: offered to validate_and_commit */
#define FRAC_XCP_ACCESS_DAQ 0x04u   /**< WRITE_DAQ may sample it */

/**
 * One window of XCP address space. [address, address + length) must not wrap past 2^32 nor
 * overlap another region (frac_xcp_init checks). The core reads `data` (and `reference` on the
 * reference page) and never writes through either pointer: writes are bytes handed to the
 * port's validate_and_commit.
 */
typedef struct {
    uint32_t address;           /**< XCP address (address extension 0), as the A2L names it */
    uint32_t length;            /**< bytes, >= 1 */
    const uint8_t *data;        /**< the memory as the ECU uses it: the working page of calibration data */
    const uint8_t *reference;   /**< reference page (flash) of the same length; NULL: not paged */
    uint8_t access;             /**< FRAC_XCP_ACCESS_* */
} frac_xcp_region;

/** One GET_ID answer: type (0 ASCII text, 1 A2L file name, ...) and its bytes. */
typedef struct {
    uint8_t type;
    uint8_t length;
    const uint8_t *text;
} frac_xcp_id;

/** Verdict of a port hook. */
typedef enum {
    FRAC_XCP_HOOK_OK = 0,        /**< done (or accepted and queued for the next step boundary) */
    FRAC_XCP_HOOK_REJECTED = 1,  /**< value outside its limits / inconsistent: ERR_OUT_OF_RANGE, nothing changed */
    FRAC_XCP_HOOK_PROTECTED = 2, /**< not writable now: ERR_WRITE_PROTECTED, nothing changed */
    FRAC_XCP_HOOK_BUSY = 3       /**< try again (e.g. NVM busy): ERR_CMD_BUSY, nothing changed */
} frac_xcp_hook_result;

/**
 * The platform services of the XCP slave. Every hook gets `ctx` back. NULL hooks disable what
 * they serve (documented per hook). No hook may call back into the frac_xcp.
 */
typedef struct {
    void *ctx;
    /** Transmit one DTO packet (len bytes, len <= MAX_DTO). 0 = queued; else dropped and counted. Needed for DAQ. */
    int (*send_dto)(void *ctx, const uint8_t *packet, uint32_t len);
    /**
     * A fresh seed for `resource` into seed[0..max_len); returns its length 1..max_len, or 0 to
     * refuse (e.g. rate limit after wrong keys: ERR_RESOURCE_TEMPORARY_NOT_ACCESSIBLE).
     * NULL: protected resources can never be unlocked.
     */
    uint32_t (*get_seed)(void *ctx, uint8_t resource, uint8_t *seed, uint32_t max_len);
    /** The expected key of `seed` into key[0..max_len); returns its length (0 = no key: UNLOCK fails). */
    uint32_t (*compute_key)(void *ctx, uint8_t resource, const uint8_t *seed, uint32_t seed_len, uint8_t *key,
                            uint32_t max_len);
    /**
     * A master write of len bytes at `offset` into region `region` (index in the map; the range is
     * inside the region, the region is writable, the XCP page is the working page). The port
     * checks the result against the A2L limits and either applies ALL bytes (atomically, between
     * two control steps) and returns FRAC_XCP_HOOK_OK, or changes nothing and says why.
     * NULL: every write is ERR_WRITE_PROTECTED.
     */
    frac_xcp_hook_result (*validate_and_commit)(void *ctx, uint32_t region, uint32_t offset, const uint8_t *data,
                                                uint32_t len);
    /** COPY_CAL_PAGE of segment 0: dst_page <- src_page (dst is the working page). NULL: ERR_CMD_UNKNOWN. */
    frac_xcp_hook_result (*copy_cal_page)(void *ctx, uint8_t src_page, uint8_t dst_page);
    /** SET_CAL_PAGE for the ECU: the controller uses `page` from the next step on. NULL: ECU stays on page 0. */
    frac_xcp_hook_result (*set_ecu_page)(void *ctx, uint8_t page);
    /**
     * SET_REQUEST STORE_CAL_REQ: start persisting the working page; the port calls
     * frac_xcp_store_cal_done() when the non-volatile copy is written. NULL: ERR_OUT_OF_RANGE.
     */
    frac_xcp_hook_result (*store_cal)(void *ctx);
} frac_xcp_port;

/** DAQ list descriptor (one cell). */
typedef struct {
    uint8_t first_odt; /**< absolute ODT number = PID of its first ODT */
    uint8_t odt_count;
    uint8_t mode;      /**< FRAC_XCP_DAQ_MODE_TIMESTAMP or 0 */
    uint8_t state;     /**< internal: selected / running / ODTs allocated */
    uint8_t event;
    uint8_t prescaler; /**< >= 1: sample every prescaler-th event */
    uint8_t counter;   /**< events since the last sample */
    uint8_t priority;  /**< stored, reported; one event channel, so it orders nothing */
} frac_xcp_daq_list;

/** ODT descriptor (one cell). */
typedef struct {
    uint16_t first_entry; /**< cell index of its first entry */
    uint8_t entry_count;
    uint8_t entries_allocated; /**< 1 once ALLOC_ODT_ENTRY ran for it */
    uint8_t bytes;             /**< sum of its entries' sizes */
    uint8_t reserved[3];
} frac_xcp_odt;

/** ODT entry (one cell): a range of one region, resolved by WRITE_DAQ. */
typedef struct {
    uint32_t offset; /**< inside the region */
    uint8_t region;  /**< index in the map */
    uint8_t size;    /**< bytes, 0 = not written (skipped) */
    uint8_t reserved[2];
} frac_xcp_odt_entry;

/**
 * One cell of DAQ memory, 8 bytes. The caller provides a static array; cells needed =
 * DAQ lists + ODTs + ODT entries (docs/xcp.md "DAQ memory").
 */
typedef union {
    frac_xcp_daq_list list;
    frac_xcp_odt odt;
    frac_xcp_odt_entry entry;
    uint32_t align;
} frac_xcp_daq_cell;

/** Fixed configuration; must outlive the frac_xcp (the core keeps the pointer). */
typedef struct {
    const frac_xcp_region *regions;
    uint32_t region_count;       /**< <= 255 */
    const frac_xcp_id *ids;      /**< GET_ID answers; unknown types answer length 0 */
    uint32_t id_count;
    const uint8_t *event_name;   /**< name of the event channel (GET_DAQ_EVENT_INFO) */
    uint8_t event_name_length;
    uint8_t event_cycle;         /**< cycle time of the event channel in event_unit, 0 = not cyclic */
    uint8_t event_unit;          /**< FRAC_XCP_UNIT_* */
    uint8_t max_cto;             /**< 8..64 (CAN FD: 64) */
    uint8_t max_dto;             /**< 8..64 (CAN FD: 64) */
    uint8_t protect;             /**< FRAC_XCP_RES_* locked at CONNECT until unlocked by seed & key */
    uint16_t checksum_max;       /**< largest BUILD_CHECKSUM block (bounds its time), >= 1 */
    frac_xcp_daq_cell *daq_cells;/**< DAQ memory, may be NULL when daq_cell_count = 0 */
    uint16_t daq_cell_count;
} frac_xcp_config;

/** One list, many uses: the counters of the slave (saturating at UINT32_MAX). */
#define FRAC_XCP_COUNTERS(X)                                                      \
    X(packets, "command packets handed to frac_xcp_command")                      \
    X(ignored, "packets ignored: empty, or not CONNECT while disconnected")       \
    X(positive, "positive responses")                                             \
    X(negative, "error responses (ERR_CMD_SYNCH included)")                       \
    X(unknown_command, "ERR_CMD_UNKNOWN")                                         \
    X(syntax, "ERR_CMD_SYNTAX: packet too short for its command")                 \
    X(locked, "ERR_ACCESS_LOCKED: resource protected")                            \
    X(out_of_map, "ranges outside the address map (ERR_ACCESS_DENIED/OUT_OF_RANGE)") \
    X(key_failures, "UNLOCK with a wrong key (the session was closed)")           \
    X(writes_committed, "writes validate_and_commit accepted")                    \
    X(writes_rejected, "writes refused: by validate_and_commit or as protected")  \
    X(daq_events, "frac_xcp_daq_event calls while connected")                     \
    X(dto_sent, "DTO packets the port accepted")                                  \
    X(dto_dropped, "DTO packets the port refused (overload)")

#define FRAC_XCP_AS_FIELD(name, text) uint32_t name;
typedef struct {
    FRAC_XCP_COUNTERS(FRAC_XCP_AS_FIELD)
} frac_xcp_counters;
#undef FRAC_XCP_AS_FIELD

/** The slave. Treat as opaque; read it through the accessors below. */
typedef struct {
    const frac_xcp_config *cfg; /**< NULL: inert (refused init) */
    frac_xcp_port port;
    frac_xcp_counters counters;
    bool connected;
    uint8_t locked;       /**< FRAC_XCP_RES_* still protected in this session */
    uint8_t session;      /**< GET_STATUS session status bits (STORE_CAL_REQ, DAQ_RUNNING) */
    uint8_t xcp_page;     /**< page UPLOAD/DOWNLOAD address (working / reference) */
    uint8_t ecu_page;     /**< page the controller uses */
    uint16_t session_id;  /**< SET_REQUEST session configuration id, reported by GET_STATUS */
    /* memory transfer address */
    uint8_t mta_kind;     /**< internal: map address or one of the core's own texts */
    uint32_t mta;         /**< map: XCP address; text: offset into mta_text */
    const uint8_t *mta_text;
    uint32_t mta_text_length;
    /* seed & key */
    uint8_t seed_resource;
    uint8_t seed_state;   /**< internal: none / being sent / sent */
    uint8_t seed_length;
    uint8_t seed_sent;
    uint8_t key_length;   /**< total announced by the first UNLOCK */
    uint8_t key_received;
    uint8_t seed[FRAC_XCP_SEED_MAX];
    uint8_t key[FRAC_XCP_KEY_MAX];
    /* DAQ */
    uint8_t daq_alloc;    /**< internal allocation phase (FREE_DAQ, ALLOC_DAQ, ALLOC_ODT, ALLOC_ODT_ENTRY) */
    uint16_t daq_lists;   /**< DAQ lists allocated */
    uint16_t odts;        /**< ODTs allocated (<= FRAC_XCP_ODT_MAX) */
    uint16_t cells_used;  /**< lists + ODTs + entries */
    uint16_t ptr_list;    /**< SET_DAQ_PTR: list, ODT, entry; ptr_valid = 0 until set */
    uint8_t ptr_odt;
    uint8_t ptr_entry;
    uint8_t ptr_valid;
    uint8_t dto[FRAC_XCP_PACKET_MAX]; /**< the DTO being built by frac_xcp_daq_event */
} frac_xcp;

/**
 * frac_xcp_init — initialise *x disconnected, DAQ memory free, both pages = working.
 * *port is copied, *cfg is kept by pointer. Returns false, and leaves *x inert (every later call
 * answers nothing and samples nothing), if a pointer is NULL, max_cto/max_dto are outside 8..64,
 * checksum_max is 0, a region is empty, wraps, overlaps another, has a NULL data pointer or more
 * than 255 regions are given, daq_cells is NULL with a non-zero count, or DAQ memory is given
 * without port->send_dto.
 */
bool frac_xcp_init(frac_xcp *x, const frac_xcp_config *cfg, const frac_xcp_port *port);

/**
 * frac_xcp_command — handle one command packet req[0..req_len) and write the response into
 * res[0..FRAC_XCP_PACKET_MAX). Returns the response length (1..max_cto), or 0 when no response is
 * due (empty packet; any command but CONNECT while disconnected). Bytes beyond a command's
 * layout (CAN padding) are ignored. now_us: the caller's monotonic clock (GET_DAQ_CLOCK).
 * Bounded time: docs/xcp.md "Cost" gives the worst case per command.
 */
uint32_t frac_xcp_command(frac_xcp *x, const uint8_t *req, uint32_t req_len, uint8_t *res, uint32_t now_us);

/**
 * frac_xcp_daq_event — the event channel `event` occurred (the control step finished): every
 * running DAQ list of that event whose prescaler is due is sampled now and its ODTs sent, one DTO
 * per ODT, PID = absolute ODT number, the first ODT carrying `timestamp` (1 us ticks) when the
 * list's TIMESTAMP mode bit is set. Only reads memory. Returns the number of DTOs handed to
 * port->send_dto (accepted or not). Call it after the step, never inside it.
 */
uint32_t frac_xcp_daq_event(frac_xcp *x, uint16_t event, uint32_t timestamp);

/** frac_xcp_store_cal_done — the port finished persisting (STORE_CAL_REQ is cleared in GET_STATUS). */
void frac_xcp_store_cal_done(frac_xcp *x);

/** frac_xcp_connected — a master is connected. */
bool frac_xcp_connected(const frac_xcp *x);

/** frac_xcp_locked — FRAC_XCP_RES_* bits still protected in this session. */
uint8_t frac_xcp_locked(const frac_xcp *x);

/** frac_xcp_ecu_page — the page the controller should use (FRAC_XCP_PAGE_*). */
uint8_t frac_xcp_ecu_page(const frac_xcp *x);

/** frac_xcp_get_counters — the counters of x (x must not be NULL; an inert x has all zero). */
const frac_xcp_counters *frac_xcp_get_counters(const frac_xcp *x);

/**
 * frac_xcp_crc16_ccitt — CRC-16/CCITT-FALSE of len bytes continuing from `crc` (start with
 * 0xFFFF): the XCP_CRC_16_CITT of BUILD_CHECKSUM. Nibble table, 2 lookups per byte.
 */
uint16_t frac_xcp_crc16_ccitt(uint16_t crc, const uint8_t *data, uint32_t len);

#ifdef __cplusplus
}
#endif

#endif /* FRAC_XCP_H */
