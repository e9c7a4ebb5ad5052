/*
 * hexapod_emu.c - the emulated robot: the firmware ELF on a simavr
 * ATmega644P at 16 MHz, USART0 on a pseudo-terminal, USART1 wired to the
 * 18 virtual AX-12 servos of vbus.h.
 *
 * stdout: first line `pty <path>`; later lines answer control commands.
 * stdin (optional control channel, one command a line):
 *   fault <id> <kind> | clear <id> | vbat <dv> | stats | quit
 * Fault kinds: noreply, corrupt, late, wrongid, overload, overheat (none clears).
 * `stats` prints `stats t_us=<n> cycles=<n> sleep_cycles=<n> stack_max=<bytes>
 * resets=<n> wdt_resets=<n> bus_tx=<n> bus_rx=<n>`.
 *
 * Pacing: real time by default (emulated time tracks the wall clock), or as
 * fast as the host runs with --fast. Host bytes enter USART0 at the wire rate
 * of 115200 baud (10 bits a byte) in emulated time, so the UART's small input
 * FIFO never overflows; USART1 traffic never waits on the pty.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <poll.h>
#include <signal.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <avr_uart.h>
#include <sim_avr.h>
#include <sim_elf.h>
#include <sim_interrupts.h>
#include <sim_irq.h>
#include <sim_regbit.h>

#include "robot_config.h"
#include "vbus.h"

#define EMU_MCU "atmega644p"
#define EMU_F_CPU 16000000ul
#define HOST_BYTE_US 87u            /* 10 bits at 115200 baud */
#define STACK_PAINT 0xA5u
#define SLICE_INSNS 2000            /* instructions between host polls */
#define SLICE_US 500u               /* emulated time between host polls, at most */

static volatile sig_atomic_t stop_requested;
static void on_signal(int sig) { (void)sig; stop_requested = 1; }

/* ---- state ---------------------------------------------------------------- */
static avr_t *avr;
static int pty_fd = -1;
static FILE *bus_log;
static bool host_xoff;

static uint8_t host_in[4096];        /* pty -> USART0 queue */
static size_t host_in_len, host_in_pos;
static uint64_t host_next_us;        /* emulated time the next byte may enter */

static uint8_t host_out[8192];       /* USART0 -> pty, when the pty is full */
static size_t host_out_len;

static uint64_t sleep_cycles;
static uint32_t resets, wdt_resets;
static uint64_t bus_tx_bytes, bus_rx_bytes;
static uint16_t stack_lo, stack_hi;  /* painted region [lo, hi) in data space */

static uint64_t emu_us(void) { return avr->cycle / (EMU_F_CPU / 1000000ul); }

/* ---- USART1 <-> virtual servos ------------------------------------------- */
#define ID_ROW(i, name, mx, my, myaw, c, sn, ic, ifm, it, dc, df, dt, tc, tf, tt) ic, ifm, it,
static const uint8_t robot_ids[] = {ROBOT_LEGS(ID_ROW)};
#undef ID_ROW

static vbus_t *bus;
static avr_irq_t *bus_in_irq;

static uint64_t emu_ns(void) { return avr->cycle * 1000u / (EMU_F_CPU / 1000000u); }

/* One line per packet: time in us, tx (to the servos) or rx, bytes in hex. */
static void bus_log_packet(void *ctx, uint64_t t_ns, vbus_dir_t dir, const uint8_t *bytes, uint16_t n)
{
    (void)ctx;
    fprintf(bus_log, "%llu %s", (unsigned long long)(t_ns / 1000u), dir == VBUS_TO_SERVOS ? "tx" : "rx");
    for (uint16_t i = 0; i < n; i++) fprintf(bus_log, " %02X", bytes[i]);
    fputc('\n', bus_log);
}

/* simavr raises the output IRQ when UDR1 is written; the byte's stop bit
 * ends one byte time later. */
static void bus_out_hook(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq; (void)param;
    bus_tx_bytes++;
    vbus_master_byte(bus, (uint8_t)value, emu_ns() + vbus_byte_ns(bus));
}

/* Servo bytes enter USART1 once their stop bit has arrived. */
static void bus_pump(void)
{
    uint64_t due;
    while (vbus_peek_due(bus, &due) && due <= emu_ns()) {
        int16_t b = vbus_pop(bus);
        if (b < 0) break;
        bus_rx_bytes++;
        avr_raise_irq(bus_in_irq, (uint32_t)b);
    }
}

static const struct {
    const char *name;
    vax12_fault_t fault;
    uint32_t param;
} fault_kinds[] = {
    {"none", VAX12_FAULT_NONE, 0},         {"noreply", VAX12_FAULT_NO_REPLY, 0},
    {"corrupt", VAX12_FAULT_CORRUPT, 0xFF}, {"late", VAX12_FAULT_LATE, 2000},
    {"wrongid", VAX12_FAULT_WRONG_ID, 253}, {"overload", VAX12_FAULT_OVERLOAD, 0},
    {"overheat", VAX12_FAULT_OVERHEAT, 0},
};

/* kind: a name above; `none` clears. Returns 0, or -1 for a bad id/kind. */
static int inject_fault(int id, const char *kind)
{
    for (size_t i = 0; i < sizeof fault_kinds / sizeof fault_kinds[0]; i++) {
        if (strcmp(kind, fault_kinds[i].name) != 0) continue;
        if (id < 0 || id > 253) return -1;
        vax12_t *s = vbus_servo(bus, (uint8_t)id);
        if (!s) return -1;
        if (fault_kinds[i].fault == VAX12_FAULT_NONE) vax12_clear_faults(s);
        else if (!vbus_set_fault(bus, (uint8_t)id, fault_kinds[i].fault, fault_kinds[i].param, 0)) return -1;
        return 0;
    }
    return -1;
}

static void set_supply_dv(int dv)
{
    for (uint8_t i = 0; i < vbus_count(bus); i++) vax12_set_voltage_dv(vbus_servo_at(bus, i), (uint8_t)dv);
}

/* ---- USART0 <-> pty -------------------------------------------------------- */
static avr_irq_t *host_in_irq;

static void host_flush_out(void)
{
    while (host_out_len) {
        ssize_t n = write(pty_fd, host_out, host_out_len);
        if (n <= 0) return; /* full, or nobody reading: keep for later */
        memmove(host_out, host_out + n, host_out_len - (size_t)n);
        host_out_len -= (size_t)n;
    }
}

static void host_out_hook(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq; (void)param;
    if (host_out_len < sizeof host_out) host_out[host_out_len++] = (uint8_t)value;
    if (host_out_len > sizeof host_out / 2) host_flush_out();
}

static void host_xon_hook(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq; (void)value; (void)param;
    host_xoff = false;
}

static void host_xoff_hook(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq; (void)value; (void)param;
    host_xoff = true;
}

static void host_poll(void)
{
    if (host_in_pos == host_in_len) {
        host_in_pos = host_in_len = 0;
        ssize_t n = read(pty_fd, host_in, sizeof host_in);
        if (n > 0) host_in_len = (size_t)n;
    }
    uint64_t now = emu_us();
    while (host_in_pos < host_in_len && !host_xoff && now >= host_next_us) {
        avr_raise_irq(host_in_irq, host_in[host_in_pos++]);
        /* No backlog credit: an idle line does not let a burst in faster. */
        host_next_us = (host_next_us + HOST_BYTE_US > now ? host_next_us : now) + HOST_BYTE_US;
    }
    host_flush_out();
}

static int open_pty(char *path, size_t path_len)
{
    int fd = posix_openpt(O_RDWR | O_NOCTTY);
    if (fd < 0 || grantpt(fd) < 0 || unlockpt(fd) < 0) return -1;
    const char *name = ptsname(fd);
    if (!name) return -1;
    snprintf(path, path_len, "%s", name);
    /* Raw mode on the slave side, and keep one slave fd open so the master
     * never reads EIO while no client is attached. */
    int slave = open(name, O_RDWR | O_NOCTTY);
    if (slave < 0) return -1;
    struct termios tio;
    if (tcgetattr(slave, &tio) == 0) {
        cfmakeraw(&tio);
        cfsetispeed(&tio, B115200);
        cfsetospeed(&tio, B115200);
        tcsetattr(slave, TCSANOW, &tio);
    }
    fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK);
    return fd;
}

/* ---- TX-complete interrupts as level interrupts ----------------------------
 * On the chip, a set TXCn flag interrupts as soon as TXCIEn is set. simavr
 * only queues an interrupt when the flag is raised while enabled. The bus
 * driver enables TXCIE1 a few instructions after writing the last byte; when
 * its UDRE interrupt had waited behind another one (a host byte), simavr can
 * end that byte in between: the flag stays set, the interrupt never runs, the
 * bus stays in transmit mode and every servo "does not answer". */
#define VECT_USART0_TX 22u /* ATmega644P vector numbers */
#define VECT_USART1_TX 30u
static avr_int_vector_t *txc_vector[2];

static void txc_find_vectors(void)
{
    for (uint8_t i = 0; i < avr->interrupts.vector_count; i++) {
        avr_int_vector_t *v = avr->interrupts.vector[i];
        if (v->vector == VECT_USART0_TX) txc_vector[0] = v;
        if (v->vector == VECT_USART1_TX) txc_vector[1] = v;
    }
    if (!txc_vector[1]) fprintf(stderr, "hexapod_emu: simavr registered no USART1 TX interrupt\n");
}

static void txc_level_check(void)
{
    for (unsigned i = 0; i < 2; i++) {
        avr_int_vector_t *v = txc_vector[i];
        if (v && !v->pending && avr_regbit_get(avr, v->raised) && avr_regbit_get(avr, v->enable))
            avr_raise_interrupt(avr, v);
    }
}

/* ---- stack painting -------------------------------------------------------- */
static void stack_paint(const elf_firmware_t *fw)
{
    /* Everything above .data + .bss is heap/stack; nothing uses a heap. */
    stack_lo = (uint16_t)(0x100u + fw->datasize + fw->bsssize);
    for (uint32_t i = 0; i < fw->symbolcount; i++) {
        const avr_symbol_t *s = fw->symbol[i];
        if (strcmp(s->symbol, "__heap_start") == 0 || strcmp(s->symbol, "_end") == 0)
            stack_lo = (uint16_t)(s->addr & 0xFFFFu);
    }
    stack_hi = (uint16_t)(avr->ramend + 1u);
    memset(avr->data + stack_lo, STACK_PAINT, stack_hi - stack_lo);
}

static uint16_t stack_max_bytes(void)
{
    uint16_t a = stack_lo;
    while (a < stack_hi && avr->data[a] == STACK_PAINT) a++;
    return (uint16_t)(stack_hi - a);
}

/* ---- control channel (stdin) ---------------------------------------------- */
static void print_stats(void)
{
    printf("stats t_us=%llu cycles=%llu sleep_cycles=%llu stack_max=%u resets=%u wdt_resets=%u "
           "bus_tx=%llu bus_rx=%llu\n",
           (unsigned long long)emu_us(), (unsigned long long)avr->cycle,
           (unsigned long long)sleep_cycles, stack_max_bytes(), resets, wdt_resets,
           (unsigned long long)bus_tx_bytes, (unsigned long long)bus_rx_bytes);
    fflush(stdout);
}

static void control_line(char *line)
{
    char cmd[16] = "", kind[16] = "";
    int id = -1;
    int n = sscanf(line, "%15s %d %15s", cmd, &id, kind);
    if (n <= 0) return;
    if (strcmp(cmd, "stats") == 0) {
        print_stats();
    } else if (strcmp(cmd, "quit") == 0) {
        stop_requested = 1;
    } else if (strcmp(cmd, "fault") == 0 && n == 3) {
        int rc = inject_fault(id, kind);
        printf(rc == 0 ? "ok fault %d %s\n" : "error fault %d %s\n", id, kind);
        fflush(stdout);
    } else if (strcmp(cmd, "clear") == 0 && n >= 2) {
        int rc = inject_fault(id, "none");
        printf(rc == 0 ? "ok clear %d\n" : "error clear %d\n", id);
        fflush(stdout);
    } else if (strcmp(cmd, "vbat") == 0 && n >= 2) {
        set_supply_dv(id);
        printf("ok vbat %d\n", id);
        fflush(stdout);
    } else {
        printf("error unknown control command\n");
        fflush(stdout);
    }
}

static bool quit_on_eof, stdin_closed;

static void control_poll(void)
{
    if (stdin_closed) return;
    static char buf[256];
    static size_t len;
    struct pollfd p = {.fd = 0, .events = POLLIN};
    if (poll(&p, 1, 0) <= 0) return;
    if (!(p.revents & (POLLIN | POLLHUP | POLLERR))) return; /* a closed pipe is POLLHUP only */
    ssize_t n = read(0, buf + len, sizeof buf - 1 - len);
    if (n <= 0) {
        /* stdin closed: the controlling program is gone (--quit-on-eof), or
         * there never was one: then keep running until a signal. */
        if (quit_on_eof) stop_requested = 1;
        else stdin_closed = true;
        return;
    }
    len += (size_t)n;
    char *nl;
    while ((nl = memchr(buf, '\n', len)) != NULL) {
        *nl = '\0';
        control_line(buf);
        size_t used = (size_t)(nl - buf) + 1;
        memmove(buf, buf + used, len - used);
        len -= used;
    }
    if (len == sizeof buf - 1) len = 0;
}

/* ---- main loop ------------------------------------------------------------- */
static uint64_t wall_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000u + (uint64_t)ts.tv_nsec / 1000u;
}

/* simavr logs to stdout, which is the control channel: errors go to stderr. */
static void log_to_stderr(avr_t *a, const int level, const char *format, va_list ap)
{
    (void)a;
    if (level <= LOG_ERROR) vfprintf(stderr, format, ap);
}

/* simavr's own sleep callback would usleep; pacing is done here instead. */
static void no_sleep(avr_t *a, avr_cycle_count_t how_long) { (void)a; (void)how_long; }

static void usage(const char *argv0)
{
    fprintf(stderr,
            "usage: %s [--fast] [--bus-log FILE] [--fault ID:KIND]... [--duration S] FIRMWARE.elf\n"
            "  --fast          run as fast as possible (default: real time)\n"
            "  --bus-log FILE  one line per bus packet: time_us, tx|rx, bytes in hex\n"
            "  --fault ID:KIND inject a virtual-servo fault at start: noreply, corrupt, late,\n"
            "                  wrongid, overload, overheat\n"
            "  --duration S    stop after S seconds of emulated time and print stats\n"
            "  --quit-on-eof   stop when stdin (the control channel) closes\n",
            argv0);
}

int main(int argc, char **argv)
{
    bool fast = false;
    double duration_s = 0;
    const char *log_path = NULL;
    char *faults[32];
    int nfaults = 0;
    static const struct option opts[] = {
        {"fast", no_argument, 0, 'f'},     {"realtime", no_argument, 0, 'r'},
        {"bus-log", required_argument, 0, 'l'}, {"fault", required_argument, 0, 'F'},
        {"duration", required_argument, 0, 'd'}, {"quit-on-eof", no_argument, 0, 'q'},
        {"help", no_argument, 0, 'h'},
        {0, 0, 0, 0}};
    int c;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (c) {
        case 'f': fast = true; break;
        case 'r': fast = false; break;
        case 'l': log_path = optarg; break;
        case 'F':
            if (nfaults < 32) faults[nfaults++] = optarg;
            break;
        case 'd': duration_s = atof(optarg); break;
        case 'q': quit_on_eof = true; break;
        case 'h': usage(argv[0]); return 0;
        default: usage(argv[0]); return 2;
        }
    }
    if (optind != argc - 1) {
        usage(argv[0]);
        return 2;
    }
    const char *elf = argv[optind];

    avr_global_logger_set(log_to_stderr);
    elf_firmware_t fw;
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(elf, &fw) != 0) {
        fprintf(stderr, "hexapod_emu: cannot read firmware %s\n", elf);
        return 1;
    }
    avr = avr_make_mcu_by_name(EMU_MCU);
    if (!avr) {
        fprintf(stderr, "hexapod_emu: simavr has no %s\n", EMU_MCU);
        return 1;
    }
    avr_init(avr);
    avr->frequency = EMU_F_CPU;
    avr->sleep = no_sleep;
    avr->log = LOG_ERROR;
    avr_load_firmware(avr, &fw);
    stack_paint(&fw);
    txc_find_vectors();

    if (log_path) {
        bus_log = fopen(log_path, "w");
        if (!bus_log) {
            fprintf(stderr, "hexapod_emu: cannot write %s: %s\n", log_path, strerror(errno));
            return 1;
        }
        /* Whole lines only: readers may follow the log while it grows. */
        setvbuf(bus_log, NULL, _IOLBF, 0);
    }
    bus = vbus_create(robot_ids, (uint8_t)sizeof robot_ids, ROBOT_SERVO_BUS_BAUD);
    if (!bus) {
        fprintf(stderr, "hexapod_emu: cannot create the servo bus\n");
        return 1;
    }
    if (bus_log) vbus_set_logger(bus, bus_log_packet, NULL);
    for (int i = 0; i < nfaults; i++) {
        char *colon = strchr(faults[i], ':');
        if (!colon || inject_fault(atoi(faults[i]), colon + 1) != 0) {
            fprintf(stderr, "hexapod_emu: bad --fault %s (want ID:KIND)\n", faults[i]);
            return 2;
        }
    }

    /* The UARTs must neither print to stdout nor usleep when polled. */
    for (char u = '0'; u <= '1'; u++) {
        uint32_t flags = 0;
        avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS(u), &flags);
        flags &= ~(uint32_t)(AVR_UART_FLAG_STDIO | AVR_UART_FLAG_POLL_SLEEP);
        avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS(u), &flags);
    }
    host_in_irq = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT),
                            host_out_hook, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON),
                            host_xon_hook, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF),
                            host_xoff_hook, NULL);
    bus_in_irq = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('1'), UART_IRQ_INPUT);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('1'), UART_IRQ_OUTPUT),
                            bus_out_hook, NULL);

    char path[128];
    pty_fd = open_pty(path, sizeof path);
    if (pty_fd < 0) {
        fprintf(stderr, "hexapod_emu: cannot open a pseudo-terminal: %s\n", strerror(errno));
        return 1;
    }
    printf("pty %s\n", path);
    fflush(stdout);

    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    signal(SIGPIPE, SIG_IGN);

    uint64_t wall0 = wall_us();
    uint64_t stop_us = duration_s > 0 ? (uint64_t)(duration_s * 1e6) : 0;
    int state = cpu_Running;
    while (!stop_requested) {
        /* A slice ends after SLICE_INSNS instructions or SLICE_US of emulated
         * time (a sleeping CPU skips ahead), so host bytes never wait long. */
        avr_cycle_count_t slice_end = avr->cycle + SLICE_US * (EMU_F_CPU / 1000000u);
        for (int i = 0; i < SLICE_INSNS && avr->cycle < slice_end; i++) {
            avr_cycle_count_t before = avr->cycle;
            bool sleeping = avr->state == cpu_Sleeping;
            uint16_t pc_before = (uint16_t)avr->pc;
            state = avr_run(avr);
            /* SLEEP and the skip to the next timer happen in the same call;
             * an interrupt ends the sleep in a later one. */
            if (sleeping || avr->state == cpu_Sleeping) sleep_cycles += avr->cycle - before - 1u;
            if (avr->pc == 0 && pc_before != 0) {
                /* Back at the reset vector: a reset (watchdog, or a jump to 0). */
                resets++;
                if (avr->data[0x54] & 0x08) wdt_resets++; /* MCUSR.WDRF */
            }
            txc_level_check();
            if (bus) bus_pump();
            if (state == cpu_Done || state == cpu_Crashed) break;
        }
        if (state == cpu_Done || state == cpu_Crashed) {
            fprintf(stderr, "hexapod_emu: firmware %s at pc 0x%04x\n",
                    state == cpu_Done ? "stopped" : "crashed", (unsigned)avr->pc);
            break;
        }
        host_poll();
        control_poll();
        uint64_t t = emu_us();
        if (stop_us && t >= stop_us) break;
        if (!fast) {
            uint64_t w = wall_us() - wall0;
            if (t > w + 2000u) usleep((useconds_t)(t - w));
        }
    }
    host_flush_out();
    print_stats();
    if (bus_log) fclose(bus_log);
    vbus_destroy(bus);
    return 0;
}
