//! # rph-hal: hardware behind small traits
//!
//! SLM and laser traits, the TI DLPC900 protocol (packets, on-the-fly commands, image header, enhanced
//! run-length encoding, phase-light-modulator encoding), drivers and an emulated DLPC900 for tests.
//! The traits and protocol code are `no_std`; anything that needs the operating system (USB through
//! rusb) sits behind features. This crate is being built up under its own issue; today it holds only
//! the crate frame so that the workspace, CI and the `thumbv7em-none-eabihf` build cover it from the start.
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]
