import { defineConfig } from "vite";

// The server serves dist/ as static files from "/", so every asset path is relative to
// the page and nothing is fetched from anywhere else (no CDN, no web fonts).
export default defineConfig({
  base: "./",
  build: {
    outDir: "dist",
    emptyOutDir: true,
    sourcemap: true,
    target: "es2022",
    assetsInlineLimit: 0,
  },
});
