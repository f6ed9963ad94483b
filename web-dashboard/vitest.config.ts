import { defineConfig } from "vitest/config";

// Unit tests of the pure modules (URL state, CSV, event merging, SSE parsing, ...): no
// browser, no server. The browser end-to-end tests live in tests/browser/.
export default defineConfig({
  test: {
    include: ["test/**/*.test.ts"],
    environment: "node",
  },
});
