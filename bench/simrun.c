/*
 * simrun - run one AVR bench ELF in simavr and pass its USART0 output to
 * stdout.
 *
 *   simrun [--mcu atmega644p] [--freq 16000000] [--max-cycles N]
 *          [--profile FILE] prog.elf
 *
 * --profile writes `<byte address hex> <cycles>` per executed instruction
 * address to FILE (map to functions with `avr-nm -n`; tools: see README).
 *
 * Services for the program (see bench/lib/benchlib.h), all on the general
 * purpose I/O registers, which nothing else uses:
 *   write GPIOR0      latch the simulator's exact cycle counter (avr->cycle)
 *   read  GPIOR1      next byte of the latched count, least significant first
 *   write GPIOR2 = n  stop now with exit status n
 * The run also ends when the program sleeps with interrupts off (status 0),
 * crashes (status 3) or exceeds --max-cycles (status 4): it never hangs.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <sim_avr.h>
#include <sim_elf.h>
#include <sim_io.h>
#include <sim_irq.h>
#include <avr_uart.h>

/* Data-space addresses of GPIOR0..2 on the ATmega644P (I/O 0x1E, 0x2A, 0x2B). */
enum { GPIOR0_ADDR = 0x3E, GPIOR1_ADDR = 0x4A, GPIOR2_ADDR = 0x4B };

typedef struct {
  uint64_t latch;
  uint8_t byte_idx;
  int stop;
  int status;
} runner_t;

static void on_uart_byte(struct avr_irq_t *irq, uint32_t value, void *param) {
  (void)irq;
  (void)param;
  putchar((int)(value & 0xFF));
}

static void on_latch(avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param) {
  runner_t *r = param;
  avr->data[addr] = v;
  r->latch = avr->cycle;
  r->byte_idx = 0;
}

static uint8_t on_read_latch(avr_t *avr, avr_io_addr_t addr, void *param) {
  (void)avr;
  (void)addr;
  runner_t *r = param;
  uint8_t b = r->byte_idx < 8 ? (uint8_t)(r->latch >> (8 * r->byte_idx)) : 0;
  r->byte_idx++;
  return b;
}

static void on_stop(avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param) {
  runner_t *r = param;
  avr->data[addr] = v;
  r->stop = 1;
  r->status = v;
}

static void usage(void) {
  fprintf(stderr, "usage: simrun [--mcu NAME] [--freq HZ] [--max-cycles N] prog.elf\n");
}

int main(int argc, char **argv) {
  const char *mcu = "atmega644p", *path = NULL, *profile = NULL;
  unsigned long freq = 16000000ul;
  unsigned long long max_cycles = 4000000000ull;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--mcu") && i + 1 < argc) {
      mcu = argv[++i];
    } else if (!strcmp(argv[i], "--freq") && i + 1 < argc) {
      freq = strtoul(argv[++i], NULL, 0);
    } else if (!strcmp(argv[i], "--max-cycles") && i + 1 < argc) {
      max_cycles = strtoull(argv[++i], NULL, 0);
    } else if (!strcmp(argv[i], "--profile") && i + 1 < argc) {
      profile = argv[++i];
    } else if (argv[i][0] == '-' || path) {
      usage();
      return 2;
    } else {
      path = argv[i];
    }
  }
  if (!path || freq == 0) {
    usage();
    return 2;
  }

  /* stdout carries only the program's output: simavr's loader chatter goes
   * to stderr. */
  fflush(stdout);
  int saved_stdout = dup(1);
  dup2(2, 1);
  elf_firmware_t fw;
  memset(&fw, 0, sizeof fw);
  int read_failed = elf_read_firmware(path, &fw) != 0;
  if (read_failed) {
    fprintf(stderr, "simrun: cannot read %s\n", path);
    return 2;
  }
  avr_t *avr = avr_make_mcu_by_name(mcu);
  if (!avr) {
    fprintf(stderr, "simrun: unknown mcu %s\n", mcu);
    return 2;
  }
  avr_init(avr);
  avr->log = 0; /* the bench's own output only */
  avr->frequency = (uint32_t)freq;
  avr_load_firmware(avr, &fw);
  fflush(stdout);
  dup2(saved_stdout, 1);
  close(saved_stdout);

  /* Raw bytes to stdout instead of simavr's line-buffered console dump. */
  uint32_t flags = 0;
  avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
  flags &= ~(uint32_t)AVR_UART_FLAG_STDIO;
  avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
  avr_irq_t *tx = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT);
  if (tx) avr_irq_register_notify(tx, on_uart_byte, NULL);

  runner_t r = {0, 0, 0, 0};
  avr_register_io_write(avr, GPIOR0_ADDR, on_latch, &r);
  avr_register_io_read(avr, GPIOR1_ADDR, on_read_latch, &r);
  avr_register_io_write(avr, GPIOR2_ADDR, on_stop, &r);

  /* Cycles spent at each flash word, when profiling. */
  uint64_t *hist = NULL;
  size_t hist_words = (size_t)avr->flashend / 2 + 1;
  if (profile) {
    hist = calloc(hist_words, sizeof *hist);
    if (!hist) {
      fprintf(stderr, "simrun: out of memory\n");
      return 2;
    }
  }
  int state = cpu_Running;
  while (!r.stop && state != cpu_Done && state != cpu_Crashed && avr->cycle < max_cycles) {
    avr_flashaddr_t pc = avr->pc;
    uint64_t before = avr->cycle;
    state = avr_run(avr);
    if (hist && pc / 2 < hist_words) hist[pc / 2] += avr->cycle - before;
  }
  fflush(stdout);
  if (hist) {
    FILE *f = fopen(profile, "w");
    if (!f) {
      fprintf(stderr, "simrun: cannot write %s\n", profile);
    } else {
      for (size_t w = 0; w < hist_words; w++)
        if (hist[w]) fprintf(f, "%zx %llu\n", w * 2, (unsigned long long)hist[w]);
      fclose(f);
    }
    free(hist);
  }

  int status = r.status;
  if (!r.stop) {
    if (state == cpu_Crashed) {
      fprintf(stderr, "simrun: %s crashed at cycle %llu\n", path, (unsigned long long)avr->cycle);
      status = 3;
    } else if (state != cpu_Done) {
      fprintf(stderr, "simrun: %s still running after %llu cycles\n", path, max_cycles);
      status = 4;
    }
  }
  avr_terminate(avr);
  return status;
}
