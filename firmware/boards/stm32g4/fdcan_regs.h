/*
 * fdcan_regs.h -- the STM32G4 FDCAN registers and message RAM this board's
 * driver uses, written from the facts of the reference manual (RM0440,
 * "FD controller area network (FDCAN)"): offsets from the instance's base,
 * bit positions, the fixed message RAM layout of the G4 (no configurable
 * sections, unlike other M_CAN parts). Only what fdcan.c touches is here.
 */
#ifndef FDCAN_REGS_H
#define FDCAN_REGS_H

#include <stdint.h>

/* ---- instances (RM0440 memory map) ------------------------------------- */
#define FDCAN1_BASE 0x40006400u
#define FDCAN1_RAM 0x4000A400u   /* SRAMCAN: 0x354 bytes per instance */
#define FDCAN_RAM_STRIDE 0x400u  /* FDCAN2 at +0x400, FDCAN3 at +0x800 */
#define FDCAN1_IT0_IRQ 21u       /* NVIC lines of FDCAN1 */
#define FDCAN1_IT1_IRQ 22u

/* ---- register offsets --------------------------------------------------- */
#define FDCAN_DBTP 0x00Cu   /* data bit timing and prescaler */
#define FDCAN_TEST 0x010u
#define FDCAN_CCCR 0x018u   /* CC control */
#define FDCAN_NBTP 0x01Cu   /* nominal bit timing and prescaler */
#define FDCAN_ECR 0x040u    /* error counters */
#define FDCAN_PSR 0x044u    /* protocol status */
#define FDCAN_TDCR 0x048u   /* transmitter delay compensation */
#define FDCAN_IR 0x050u     /* interrupt flags, write 1 to clear */
#define FDCAN_IE 0x054u     /* interrupt enable */
#define FDCAN_ILS 0x058u    /* interrupt line select (per group) */
#define FDCAN_ILE 0x05Cu    /* interrupt line enable */
#define FDCAN_RXGFC 0x080u  /* global filter configuration */
#define FDCAN_RXF0S 0x090u  /* RX FIFO 0 status */
#define FDCAN_RXF0A 0x094u  /* RX FIFO 0 acknowledge */
#define FDCAN_TXBC 0x0C0u   /* TX buffer configuration */
#define FDCAN_TXFQS 0x0C4u  /* TX FIFO/queue status */
#define FDCAN_TXBRP 0x0C8u  /* TX buffer request pending */
#define FDCAN_TXBAR 0x0CCu  /* TX buffer add request */
#define FDCAN_TXBCR 0x0D0u  /* TX buffer cancellation request */
#define FDCAN_TXBTO 0x0D4u  /* TX buffer transmission occurred */
#define FDCAN_TXBCF 0x0D8u  /* TX buffer cancellation finished */
#define FDCAN_REG_SPAN 0x104u /* through CKDIV at 0x100 */

/* CCCR */
#define FDCAN_CCCR_INIT (1u << 0)
#define FDCAN_CCCR_CCE (1u << 1)
#define FDCAN_CCCR_MON (1u << 5)
#define FDCAN_CCCR_DAR (1u << 6)
#define FDCAN_CCCR_TEST (1u << 7)
#define FDCAN_CCCR_FDOE (1u << 8)
#define FDCAN_CCCR_BRSE (1u << 9)
#define FDCAN_CCCR_TXP (1u << 14)

/* NBTP: NSJW[31:25] NBRP[24:16] NTSEG1[15:8] NTSEG2[6:0], each value - 1 */
#define FDCAN_NBTP_VAL(sjw, brp, seg1, seg2)                                                 \
    ((((uint32_t)(sjw)-1u) << 25) | (((uint32_t)(brp)-1u) << 16) |                        \
     (((uint32_t)(seg1)-1u) << 8) | ((uint32_t)(seg2)-1u))
/* DBTP: TDC bit 23, DBRP[20:16] DTSEG1[12:8] DTSEG2[7:4] DSJW[3:0], value - 1 */
#define FDCAN_DBTP_TDC (1u << 23)
#define FDCAN_DBTP_VAL(sjw, brp, seg1, seg2)                                                 \
    ((((uint32_t)(brp)-1u) << 16) | (((uint32_t)(seg1)-1u) << 8) |                        \
     (((uint32_t)(seg2)-1u) << 4) | ((uint32_t)(sjw)-1u))
/* TDCR: TDCO[14:8] TDCF[6:0] (in minimum time quanta) */
#define FDCAN_TDCR_VAL(tdco, tdcf) ((((uint32_t)(tdco)) << 8) | ((uint32_t)(tdcf)))

/* ECR: TEC[7:0] REC[14:8] RP bit 15 CEL[23:16] */
#define FDCAN_ECR_TEC(v) ((v)&0xFFu)
#define FDCAN_ECR_REC(v) (((v) >> 8) & 0x7Fu)
#define FDCAN_ECR_RP (1u << 15)

/* PSR: LEC[2:0] ACT[4:3] EP bit 5 EW bit 6 BO bit 7 */
#define FDCAN_PSR_LEC_MASK 0x7u
#define FDCAN_PSR_EP (1u << 5)
#define FDCAN_PSR_EW (1u << 6)
#define FDCAN_PSR_BO (1u << 7)

/* IR / IE (the G4 layout) */
#define FDCAN_IR_RF0N (1u << 0)
#define FDCAN_IR_RF0F (1u << 1)
#define FDCAN_IR_RF0L (1u << 2)
#define FDCAN_IR_TC (1u << 7)
#define FDCAN_IR_TCF (1u << 8)
#define FDCAN_IR_TFE (1u << 9)
#define FDCAN_IR_ELO (1u << 16)
#define FDCAN_IR_EP (1u << 17)
#define FDCAN_IR_EW (1u << 18)
#define FDCAN_IR_BO (1u << 19)

/* ILS: one bit per group of IR flags; set = interrupt line 1 */
#define FDCAN_ILS_RXFIFO0 (1u << 0) /* RF0N RF0F RF0L */
#define FDCAN_ILS_RXFIFO1 (1u << 1) /* RF1N RF1F RF1L */
#define FDCAN_ILS_SMSG (1u << 2)    /* HPM TC TCF */
#define FDCAN_ILS_TFERR (1u << 3)   /* TFE TEFN TEFF TEFL */
#define FDCAN_ILS_MISC (1u << 4)    /* TSW MRAF TOO */
#define FDCAN_ILS_BERR (1u << 5)    /* ELO EP */
#define FDCAN_ILS_PERR (1u << 6)    /* EW BO WDI PEA PED ARA */
#define FDCAN_ILE_EINT0 (1u << 0)
#define FDCAN_ILE_EINT1 (1u << 1)

/* RXGFC: RRFE bit 0 RRFS bit 1 ANFE[3:2] ANFS[5:4] LSS[20:16] LSE[27:24] */
#define FDCAN_RXGFC_RRFE (1u << 0)
#define FDCAN_RXGFC_RRFS (1u << 1)
#define FDCAN_RXGFC_ANFE(v) ((uint32_t)(v) << 2)
#define FDCAN_RXGFC_ANFS(v) ((uint32_t)(v) << 4)
#define FDCAN_RXGFC_ANF_REJECT 2u     /* non-matching frames: reject */
#define FDCAN_RXGFC_LSS(n) ((uint32_t)(n) << 16)
#define FDCAN_RXGFC_LSE(n) ((uint32_t)(n) << 24)
#define FDCAN_RXGFC_LSS_OF(v) (((v) >> 16) & 0x1Fu)
#define FDCAN_RXGFC_ANFS_OF(v) (((v) >> 4) & 0x3u)

/* RXF0S: F0FL[3:0] F0GI[9:8] F0PI[17:16] F0F bit 24 RF0L bit 25 */
#define FDCAN_RXF0S_FL(v) ((v)&0xFu)
#define FDCAN_RXF0S_GI(v) (((v) >> 8) & 0x3u)
#define FDCAN_RXF0S_PI(v) (((v) >> 16) & 0x3u)
#define FDCAN_RXF0S_F0F (1u << 24)
#define FDCAN_RXF0S_RF0L (1u << 25)

/* TXBC: TFQM bit 24 (0 = FIFO, 1 = queue) */
#define FDCAN_TXBC_TFQM (1u << 24)
/* TXFQS: TFFL[2:0] TFGI[9:8] TFQPI[17:16] TFQF bit 21 */
#define FDCAN_TXFQS_FL(v) ((v)&0x7u)
#define FDCAN_TXFQS_GI(v) (((v) >> 8) & 0x3u)
#define FDCAN_TXFQS_PI(v) (((v) >> 16) & 0x3u)
#define FDCAN_TXFQS_TFQF (1u << 21)

/* ---- message RAM (fixed on the G4; byte offsets in the instance's RAM) --- */
#define FDCAN_RAM_FLS 0x000u      /* 28 standard filters, 1 word each */
#define FDCAN_RAM_FLS_N 28u
#define FDCAN_RAM_FLE 0x070u      /* 8 extended filters, 2 words each */
#define FDCAN_RAM_RF0 0x0B0u      /* RX FIFO 0: 3 elements of 18 words */
#define FDCAN_RAM_RF1 0x188u      /* RX FIFO 1 */
#define FDCAN_RAM_TEF 0x260u      /* TX event FIFO: 3 elements of 2 words */
#define FDCAN_RAM_TXB 0x278u      /* TX buffers: 3 elements of 18 words */
#define FDCAN_RAM_SIZE 0x350u
#define FDCAN_ELEM_BYTES 72u      /* 2 header words + 64 data bytes */
#define FDCAN_FIFO_N 3u

/* Element header word 0 (RX and TX): ESI 31 XTD 30 RTR 29 ID[28:0]; an 11-bit
 * identifier sits in ID[28:18]. */
#define FDCAN_E0_ESI (1u << 31)
#define FDCAN_E0_XTD (1u << 30)
#define FDCAN_E0_RTR (1u << 29)
#define FDCAN_E0_STDID_SHIFT 18u
#define FDCAN_E0_EXTID_MASK 0x1FFFFFFFu
/* Word 1: RX ANMF 31 FIDX[30:24] FDF 21 BRS 20 DLC[19:16] RXTS[15:0];
 *         TX MM[31:24] EFC 23 FDF 21 BRS 20 DLC[19:16]. */
#define FDCAN_E1_FDF (1u << 21)
#define FDCAN_E1_BRS (1u << 20)
#define FDCAN_E1_DLC_SHIFT 16u
#define FDCAN_E1_DLC(v) (((v) >> 16) & 0xFu)

/* Standard filter element: SFT[31:30] SFEC[29:27] SFID1[26:16] SFID2[10:0] */
#define FDCAN_SFT_RANGE 0u   /* SFID1 ... SFID2 */
#define FDCAN_SFT_DUAL 1u    /* SFID1 or SFID2 */
#define FDCAN_SFT_MASK 2u    /* SFID1 = filter, SFID2 = mask */
#define FDCAN_SFT_OFF 3u
#define FDCAN_SFEC_FIFO0 1u
#define FDCAN_SFE(sft, sfec, id1, id2)                                                   \
    (((uint32_t)(sft) << 30) | ((uint32_t)(sfec) << 27) | (((uint32_t)(id1)&0x7FFu) << 16) | \
     ((uint32_t)(id2)&0x7FFu))
#define FDCAN_SFE_SFT(v) ((v) >> 30)
#define FDCAN_SFE_SFEC(v) (((v) >> 27) & 0x7u)
#define FDCAN_SFE_ID1(v) (((v) >> 16) & 0x7FFu)
#define FDCAN_SFE_ID2(v) ((v)&0x7FFu)

#endif /* FDCAN_REGS_H */
