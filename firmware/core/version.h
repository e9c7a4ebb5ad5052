/* version.h - firmware identity, reported by the `version` command. */
#ifndef VERSION_H
#define VERSION_H

#define FW_NAME "hexapod-fw"
#define FW_VERSION "0.1.0"
/* Bump when the command language in shared/protocol.md changes incompatibly. */
#define FW_PROTOCOL_VERSION 1

#endif
