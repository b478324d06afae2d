# shellcheck shell=bash
# Helpers for firmware ELFs of firmware/: their memory figures, and a run under QEMU with
# semihosting. Sourced (after scripts/lib/embedded-toolchain.sh, for embedded_log and
# embedded_die) by scripts/run-firmware-smoke; not meant to be run.
#
#   firmware_elf_figures ELF
#       Prints the ELF's allocated sections (`llvm-size -A`, else `size -A`) and
#           flash      = .vector_table + .text + .rodata + .ARM.extab + .ARM.exidx + .data
#                        (.data's load image is in flash, copied to RAM at reset)
#           static RAM = .stack + .data + .bss
#                        (.stack is the main stack reservation of firmware/link.x)
#       and sets FIRMWARE_FLASH_BYTES, FIRMWARE_RAM_BYTES, FIRMWARE_STACK_BYTES. Fails if
#       the ELF has another allocated section (it would be counted nowhere).
#
#   firmware_check_no_checkout_path ELF
#       Fails, naming the first string found, if ELF holds the checkout's absolute path
#       ($EMBEDDED_REPO), the build machine's, which is remapped at build time
#       (scripts/lib/embedded-toolchain.sh).
#
#   firmware_check_limit NAME VALUE MAX
#       Fails with a message if VALUE > MAX, else prints that it is within.
#
#   firmware_qemu_run ELF TIMEOUT_S LOG [APPEND]
#       Runs ELF in qemu-system-arm ($FIRMWARE_QEMU_MACHINE, default mps2-an386, CPU
#       $FIRMWARE_QEMU_CPU, default cortex-m4) with semihosting on the host's files
#       (target=native) and deterministic instruction counting (-icount shift=0: one
#       instruction per ns of virtual time), APPEND (if given) as its command line
#       (-append; words must not contain spaces). The program's output (QEMU writes
#       semihosting console output to stderr) is shown and saved in LOG. Returns QEMU's
#       exit status, i.e. the program's semihosting exit status (124: timed out), and
#       sets FIRMWARE_QEMU_SECONDS to the wall time of the run.
#
#   firmware_expect_ok STATUS LOG OK_LINE TIMEOUT_S
#       Fails unless STATUS is 0 and LOG has the line OK_LINE.

FIRMWARE_QEMU_MACHINE=${FIRMWARE_QEMU_MACHINE:-mps2-an386}
FIRMWARE_QEMU_CPU=${FIRMWARE_QEMU_CPU:-cortex-m4}
FIRMWARE_FLASH_SECTIONS=(.vector_table .text .rodata .ARM.extab .ARM.exidx .data)
FIRMWARE_RAM_SECTIONS=(.stack .data .bss)
# Sections that take no memory on the target.
FIRMWARE_IGNORED_SECTIONS=(.comment .ARM.attributes .symtab .strtab .shstrtab)

firmware_elf_figures() {
    local elf=$1 size_tool
    if command -v llvm-size >/dev/null; then
        size_tool=llvm-size
    elif command -v size >/dev/null; then
        size_tool=size
    else
        embedded_die "neither llvm-size nor size found (packages llvm or binutils)"
    fi
    local table
    table=$("$size_tool" -A "$elf") || embedded_die "$size_tool -A $elf failed"

    local -A sizes=()
    local name bytes _addr
    while read -r name bytes _addr; do
        [[ $name == .* && $bytes =~ ^[0-9]+$ ]] || continue
        sizes[$name]=$bytes
    done <<<"$table"

    local flash=0 ram=0 s known
    for s in "${FIRMWARE_FLASH_SECTIONS[@]}"; do flash=$((flash + ${sizes[$s]:-0})); done
    for s in "${FIRMWARE_RAM_SECTIONS[@]}"; do ram=$((ram + ${sizes[$s]:-0})); done
    for s in "${!sizes[@]}"; do
        known=0
        for name in "${FIRMWARE_FLASH_SECTIONS[@]}" "${FIRMWARE_RAM_SECTIONS[@]}" \
            "${FIRMWARE_IGNORED_SECTIONS[@]}"; do
            [[ $s == "$name" ]] && known=1
        done
        ((known)) || ((${sizes[$s]} == 0)) ||
            embedded_die "$elf: section $s (${sizes[$s]} bytes) is neither flash nor RAM in scripts/lib/firmware.sh"
    done

    # Results for the caller.
    # shellcheck disable=SC2034
    FIRMWARE_FLASH_BYTES=$flash
    # shellcheck disable=SC2034
    FIRMWARE_RAM_BYTES=$ram
    FIRMWARE_STACK_BYTES=${sizes[.stack]:-0}
    echo "sections of ${elf##*/} ($size_tool -A):"
    for s in "${FIRMWARE_FLASH_SECTIONS[@]}" .stack .bss; do
        [[ -n ${sizes[$s]:-} ]] && printf '  %-14s %8d bytes\n' "$s" "${sizes[$s]}"
    done
    printf 'flash      %8d bytes (%s KiB) = %s\n' "$flash" "$(firmware_kib "$flash")" \
        "$(firmware_join ' + ' "${FIRMWARE_FLASH_SECTIONS[@]}")"
    printf 'static RAM %8d bytes (%s KiB) = %s (.stack: %d bytes reserved for the main stack)\n' \
        "$ram" "$(firmware_kib "$ram")" "$(firmware_join ' + ' "${FIRMWARE_RAM_SECTIONS[@]}")" \
        "$FIRMWARE_STACK_BYTES"
}

# KiB with one decimal.
firmware_kib() { printf '%d.%d' $(($1 / 1024)) $(($1 * 10 / 1024 % 10)); }

firmware_join() {
    local sep=$1 out=$2
    shift 2
    local x
    for x in "$@"; do out+=$sep$x; done
    printf '%s' "$out"
}

firmware_check_no_checkout_path() {
    local elf=$1 pattern found
    pattern="$(printf '%s' "$EMBEDDED_REPO" | sed 's/[][\.*^$+?(){}|]/\\&/g')/[[:graph:]]*"
    found=$(grep -a -o -E -m 1 "$pattern" "$elf" | head -n 1) || true
    if [[ -n $found ]]; then
        embedded_die "${elf##*/} holds the checkout's path: $found (built without the path remapped?)"
    fi
    echo "${elf##*/}: no checkout path in the image"
}

firmware_check_limit() {
    local name=$1 value=$2 max=$3
    ((value <= max)) || embedded_die "$name is $value bytes, over its limit of $max bytes"
    echo "$name $value bytes <= limit $max bytes"
}

firmware_qemu_run() {
    local elf=$1 timeout_s=$2 log=$3 append=${4-}
    # shellcheck disable=SC2054  # the comma is part of the -semihosting-config value
    local args=(-machine "$FIRMWARE_QEMU_MACHINE" -cpu "$FIRMWARE_QEMU_CPU" -nographic
        -icount shift=0 -semihosting-config enable=on,target=native -kernel "$elf")
    [[ -z $append ]] || args+=(-append "$append")
    local start end status=0
    start=$(date +%s%N)
    timeout "$timeout_s" qemu-system-arm "${args[@]}" </dev/null 2>&1 | tee "$log" || status=$?
    end=$(date +%s%N)
    # shellcheck disable=SC2034  # result for the caller
    FIRMWARE_QEMU_SECONDS=$(printf '%d.%03d' $(((end - start) / 1000000000)) \
        $(((end - start) / 1000000 % 1000)))
    return "$status"
}

firmware_expect_ok() {
    local status=$1 log=$2 ok_line=$3 timeout_s=$4
    if ((status == 124)); then
        embedded_die "QEMU timed out after ${timeout_s}s (program hung?)"
    elif ((status != 0)); then
        embedded_die "firmware exited with status $status"
    elif ! grep -qxF "$ok_line" "$log"; then
        embedded_die "firmware exited 0 but did not print '$ok_line'"
    fi
}
