// Debian's Chromium as the tests launch it (playwright-core, no browser download): headless,
// in a fresh profile, without the background traffic this machine's closed network refuses.
'use strict';

const fs = require('node:fs');
const os = require('node:os');
const path = require('node:path');
const { chromium } = require('playwright-core');

/** A persistent context in a new temporary profile, 1400 x 900. */
async function launch() {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'shyway-chromium-'));
  return chromium.launchPersistentContext(dir, {
    executablePath: process.env.CHROMIUM_PATH || '/usr/bin/chromium',
    args: [
      '--headless',
      '--no-sandbox',
      '--disable-gpu',
      '--disable-quic',
      '--no-first-run',
      '--disable-background-networking',
      '--disable-component-update',
      '--disable-sync',
    ],
    viewport: { width: 1400, height: 900 },
  });
}

module.exports = { launch };
